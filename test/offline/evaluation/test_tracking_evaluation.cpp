// The tracking evaluation's covariance honesty: the normalised estimation error squared itself,
// and its figures on a short simulated drive (every frame's NEES against the truth).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "../../core/pipeline/shipped_model.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/evaluation/tracking_evaluation.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"

namespace ir_terrain::offline::evaluation {
namespace {

TEST(TrackingEvaluation, NormalisedErrorSquaredWeighsEachAxisByItsVariance) {
  Eigen::VectorXd e(3);
  e << 0.2, -0.3, 0.0;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
  P.diagonal() << 0.04, 0.01, 1.0;
  EXPECT_NEAR(normalisedErrorSquared(e, P), 0.04 / 0.04 + 0.09 / 0.01, 1e-12);
  // Correlated: e^T P^-1 e of a 2x2 by hand.
  Eigen::VectorXd e2(2);
  e2 << 1.0, 1.0;
  Eigen::MatrixXd P2(2, 2);
  P2 << 2.0, 1.0, 1.0, 2.0;  // inverse (1/3) [2 -1; -1 2]
  EXPECT_NEAR(normalisedErrorSquared(e2, P2), 2.0 / 3.0, 1e-12);
  // Not positive definite: no figure rather than a wrong one.
  P(2, 2) = -1.0;
  EXPECT_TRUE(std::isnan(normalisedErrorSquared(e, P)));
  EXPECT_THROW(normalisedErrorSquared(e2, P), common::InvalidInput);
}

TEST(TrackingEvaluation, GivesTheCovarianceHonestyOfEveryTrackedFrame) {
  // 8 frames of the default drive, written as a dataset.
  const std::string dir = testing::TempDir() + "tracking_evaluation_drive";
  std::filesystem::remove_all(dir);  // a run before may have left other frames
  const simulation::SimulationParams params = simulation::DefaultDrive::params();
  simulation::DriveSimulation sim(params);
  {
    dataset::DatasetWriter writer(dir, sim.intrinsics());
    cv::Mat image, labels;
    common::StampedPose pose;
    for (int i = 0; i < 8; ++i) {
      sim.renderFrame(i, image, labels, pose);
      writer.addFrame(i, image, labels, pose);
    }
    writer.writePoses();
  }
  const TrackingEvaluation e =
      evaluateTracking(dataset::Dataset::open(dir), pipeline::test::shippedModel(), {}, 0);
  EXPECT_EQ(e.frames, 8);
  EXPECT_GT(e.measured_share, 0.8);
  for (const double share : {e.pose_nees_share95, e.position_nees_share95, e.rotation_nees_share95,
                             e.twist_nees_share95}) {
    EXPECT_GE(share, 0.0);
    EXPECT_LE(share, 1.0);
  }
  EXPECT_GT(e.pose_nees_median, 0.0);
  EXPECT_TRUE(std::isfinite(e.pose_nees_median));
  EXPECT_GT(e.twist_nees_median, 0.0);
  EXPECT_TRUE(std::isfinite(e.twist_nees_median));
  const std::string json = trackingJson(e);
  for (const char* key :
       {"\"pose_nees_median\"", "\"pose_nees_share95\"", "\"position_nees_share95\"",
        "\"rotation_nees_share95\"", "\"twist_nees_median\"", "\"twist_nees_share95\""}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
  EXPECT_NE(trackingText(e).find("covariance honesty"), std::string::npos);
}

}  // namespace
}  // namespace ir_terrain::offline::evaluation
