// The terrain pipeline on frames of the default drive with the shipped MLP-LM model: frozen
// frames of a thermal camera's flat-field correction (the image repeats for 1-3 s while the
// rover drives on) are held without flicker and without losing the pose; time going backwards
// restarts tracking. The figures are measured against the simulator's ground truth; the model
// is the shipped one (shipped_model.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/evaluation/tracking_evaluation.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/tracking/camera_mounting.h"
#include "ir_terrain/tracking/ground_level.h"
#include "ir_terrain/tracking/terrain_tracker.h"
#include "shipped_model.h"

namespace ir_terrain::pipeline {
namespace {

using offline::simulation::DefaultDrive;
using test::kStaleModel;

struct DriveFrame {
  cv::Mat image, labels;
  common::StampedPose pose;
};

class PipelineOnTheDefaultDrive : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = test::shippedModel();
    sim_ = std::make_unique<offline::simulation::DriveSimulation>(
        offline::simulation::DefaultDrive::params());
  }
  static void TearDownTestSuite() {
    model_.reset();
    sim_.reset();
  }
  static const DriveFrame& frame(int index) {
    static std::map<int, DriveFrame> frames;
    auto it = frames.find(index);
    if (it == frames.end()) {
      DriveFrame f;
      sim_->renderFrame(index, f.image, f.labels, f.pose);
      it = frames.emplace(index, f).first;
    }
    return it->second;
  }
  static const common::CameraIntrinsics& intrinsics() { return sim_->intrinsics(); }
  static double frameInterval() { return frame(1).pose.stamp - frame(0).pose.stamp; }
  // The camera's true pose at a frame, without rendering it (the sanitizer build renders slowly).
  static Eigen::Isometry3d trueWorldTCamera(int index) {
    return sim_->trajectory().frame(index).world_T_camera;
  }

  static std::shared_ptr<const learning::TerrainModel> model_;
  static std::unique_ptr<offline::simulation::DriveSimulation> sim_;
};

std::shared_ptr<const learning::TerrainModel> PipelineOnTheDefaultDrive::model_;
std::unique_ptr<offline::simulation::DriveSimulation> PipelineOnTheDefaultDrive::sim_;

double positionError(const Eigen::Isometry3d& odom_T_camera, const Eigen::Isometry3d& odom_T_gt) {
  return (odom_T_camera.translation() - odom_T_gt.translation()).norm();
}

TEST_F(PipelineOnTheDefaultDrive, HoldsAFlatFieldFreezeWithoutFlickerOrLosingThePose) {
  // 20 real frames, a 1.5 s freeze on the last of them (the rover drives on: the next real
  // frame is the one the camera sees 1.5 s later), then 20 real frames again.
  const double dt = frameInterval();
  const int before = 20, frozen = static_cast<int>(std::lround(1.5 / dt)), after = 20;
  TerrainPipeline pipeline(model_);
  FrameResult out;
  cv::Mat held_labels;
  Eigen::Isometry3d odom_T_world = Eigen::Isometry3d::Identity();
  double worst_error_after = 0, worst_rotation_after = 0;
  int tracking_after = 0;
  for (int i = 0; i < before + frozen + after; ++i) {
    const bool is_frozen = i >= before && i < before + frozen;
    const DriveFrame& f = frame(is_frozen ? before - 1 : i);
    const double stamp = frame(0).pose.stamp + i * dt;
    pipeline.process(f.image, stamp, intrinsics(), out);
    const tracking::TrackingFrame& t = out.tracking;
    ASSERT_TRUE(t.odom_T_camera.matrix().allFinite()) << "frame " << i;
    EXPECT_NE(t.state, tracking::TrackingState::kLost) << "frame " << i << ": " << t.failure;
    EXPECT_NE(t.state, tracking::TrackingState::kReset) << "frame " << i << ": " << t.failure;
    if (i == 0) odom_T_world = t.odom_T_camera * f.pose.world_T_camera.inverse();
    if (i == before - 1) held_labels = out.segmentation.labels.clone();
    if (is_frozen) {
      EXPECT_TRUE(out.frozen) << "frame " << i;
      EXPECT_EQ(t.state, tracking::TrackingState::kFrozen) << "frame " << i;
      ASSERT_EQ(cv::norm(out.segmentation.labels, held_labels, cv::NORM_INF), 0.0)
          << "the labels of frozen frame " << i << " changed";
      // The pose follows the motion model: towards where the camera really is by then.
      const Eigen::Isometry3d truth_now = odom_T_world * trueWorldTCamera(i);
      // Measured: at most 0.31 m after 1.5 s (6 m driven).
      EXPECT_LT(positionError(t.odom_T_camera, truth_now), 0.5) << "frozen frame " << i;
    } else {
      EXPECT_FALSE(out.frozen) << "frame " << i;
    }
    if (i >= before + frozen) {
      const Eigen::Isometry3d truth = odom_T_world * f.pose.world_T_camera;
      worst_error_after = std::max(worst_error_after, positionError(t.odom_T_camera, truth));
      worst_rotation_after = std::max(
          worst_rotation_after,
          Eigen::AngleAxisd(t.odom_T_camera.linear().transpose() * truth.linear()).angle() * 180 /
              M_PI);
      tracking_after += t.state == tracking::TrackingState::kTracking;
    }
  }
  std::printf(
      "after the freeze: %d of %d frames tracking, worst position error %.3f m, rotation %.2f "
      "deg\n",
      tracking_after, after, worst_error_after, worst_rotation_after);
  // Measured (2026-12-22): 20 of 20 tracking, 0.30 m and 0.58 deg (the camera drove 6 m
  // unseen, and the first frame after it is matched 1.5 s apart).
  EXPECT_GE(tracking_after, after - 5) << "tracking did not resume after the freeze";
  EXPECT_LT(worst_error_after, 1.5);
  EXPECT_LT(worst_rotation_after, 4.0);
}

TEST_F(PipelineOnTheDefaultDrive, ProcessesARepeatedFrameWhenHoldingIsOffOrTheResultIsAnother) {
  TerrainPipelineParams params;
  params.hold_frozen_frames = false;
  TerrainPipeline off(model_, params);
  FrameResult out;
  off.process(frame(0).image, out);
  off.process(frame(0).image, out);
  EXPECT_FALSE(out.frozen);

  // Holding needs the last result: a fresh FrameResult is filled by processing the frame.
  TerrainPipeline on(model_);
  FrameResult first, second;
  on.process(frame(0).image, first);
  on.process(frame(0).image, second);
  EXPECT_FALSE(second.frozen);
  EXPECT_EQ(second.keypoints.size(), first.keypoints.size());
  on.process(frame(0).image, second);
  EXPECT_TRUE(second.frozen);
  // New settings apply to the next frame even if it repeats the last one.
  TerrainPipelineParams stricter = on.params();
  stricter.segmentation.threshold = 0.9;
  on.setParams(stricter);
  on.process(frame(0).image, second);
  EXPECT_FALSE(second.frozen);
  EXPECT_GT(cv::countNonZero(second.segmentation.labels == 0),
            cv::countNonZero(first.segmentation.labels == 0))
      << "a stricter threshold leaves more pixels unlabelled " << kStaleModel;
}

TEST_F(PipelineOnTheDefaultDrive, AFreezeLongerThanTheLimitIsProcessedAgain) {
  TerrainPipelineParams params;
  params.max_frozen_s = 0.2;
  TerrainPipeline pipeline(model_, params);
  FrameResult out;
  const double dt = frameInterval();
  int held = 0;
  for (int i = 0; i < 12; ++i) {
    pipeline.process(frame(0).image, frame(0).pose.stamp + i * dt, intrinsics(), out);
    held += out.frozen;
  }
  // Held while within 0.2 s of the last different frame; after that the camera is stuck.
  EXPECT_EQ(held, static_cast<int>(std::floor(0.2 / dt + 1e-9)));
  EXPECT_FALSE(out.frozen);
}

TEST_F(PipelineOnTheDefaultDrive, TimeGoingBackwardsRestartsTrackingAtTheSamePose) {
  TerrainPipeline pipeline(model_);
  FrameResult out;
  for (int i = 0; i < 6; ++i) {
    pipeline.process(frame(i).image, frame(i).pose.stamp, intrinsics(), out);
  }
  EXPECT_EQ(out.tracking.state, tracking::TrackingState::kTracking);
  const Eigen::Isometry3d before = out.tracking.odom_T_camera;
  // The bag restarts: frame 0 again, with its old stamp.
  pipeline.process(frame(0).image, frame(0).pose.stamp, intrinsics(), out);
  EXPECT_FALSE(out.frozen);
  EXPECT_EQ(out.tracking.state, tracking::TrackingState::kReset);
  EXPECT_TRUE(out.tracking.odom_T_camera.isApprox(before, 1e-9));
  pipeline.process(frame(1).image, frame(1).pose.stamp, intrinsics(), out);
  EXPECT_TRUE(out.tracking.state == tracking::TrackingState::kTracking ||
              out.tracking.state == tracking::TrackingState::kInitializing)
      << toString(out.tracking.state);
}

// The predicted pose is for the next frame: one frame interval after this frame's stamp, and
// it is where the next frame's prior (the pose predicted before its measurement) comes from.
TEST_F(PipelineOnTheDefaultDrive, ThePredictedPoseCarriesTheTimeItIsPredictedFor) {
  TerrainPipeline pipeline(model_);
  FrameResult out;
  pipeline.process(frame(0).image, frame(0).pose.stamp, intrinsics(), out);
  EXPECT_DOUBLE_EQ(out.tracking.predicted_stamp, frame(0).pose.stamp)
      << "the first frame has nothing to predict with";
  for (int i = 1; i < 5; ++i) {
    pipeline.process(frame(i).image, frame(i).pose.stamp, intrinsics(), out);
    const double interval = frame(i).pose.stamp - frame(i - 1).pose.stamp;
    ASSERT_GT(interval, 0);
    EXPECT_NEAR(out.tracking.predicted_stamp, frame(i).pose.stamp + interval, 1e-9)
        << "frame " << i;
  }
  const Eigen::Isometry3d predicted = out.tracking.odom_T_camera_predicted;
  pipeline.process(frame(5).image, frame(5).pose.stamp, intrinsics(), out);
  EXPECT_TRUE(out.tracking.odom_T_camera_prior.isApprox(predicted, 1e-6))
      << "the prior of frame 5 is not the prediction made at frame 4 for its time";
}

// Elevation of a camera axis (its z component in a z-up frame), degrees.
double elevationDeg(const Eigen::Matrix3d& frame_R_camera, int axis) {
  return common::toDegrees(std::asin(std::clamp(frame_R_camera(2, axis), -1.0, 1.0)));
}

TEST_F(PipelineOnTheDefaultDrive, TheGroundLevelsOdomWithoutABaseFrame) {
  // The simulator's camera looks 7 deg down (DriveParams::tilt_down_deg): the tracker's odom,
  // the first camera pose taken as level, is pitched by that much. The ground planes of the
  // first frames put its z up, so that the camera's pitch and roll in odom are the true ones.
  TerrainPipeline pipeline(model_);
  FrameResult out;
  tracking::GroundLevel level;
  int known_at = -1;
  for (int i = 0; i < 30 && known_at < 0; ++i) {
    pipeline.process(frame(i).image, frame(i).pose.stamp, intrinsics(), out);
    level.add(out.tracking.ground_up);
    if (level.known()) known_at = i;
  }
  ASSERT_GE(known_at, 0) << "no ground fitted in 30 frames";
  EXPECT_LE(known_at, tracking::GroundLevel::kSamples + 2) << "the level took long";
  const tracking::CameraMounting levelled = tracking::CameraMounting::cameraLevelled(level.up());
  const tracking::CameraMounting assumed = tracking::CameraMounting::cameraOnly();
  double worst_pitch = 0, worst_roll = 0, assumed_pitch = 0;
  for (int i = known_at + 1; i < known_at + 20; ++i) {
    pipeline.process(frame(i).image, frame(i).pose.stamp, intrinsics(), out);
    const Eigen::Matrix3d truth = frame(i).pose.world_T_camera.linear();
    const Eigen::Matrix3d odom = levelled.odomTCamera(out.tracking.odom_T_camera).linear();
    // The optical axis (z) gives the pitch, the image's x axis the roll.
    worst_pitch = std::max(worst_pitch, std::abs(elevationDeg(odom, 2) - elevationDeg(truth, 2)));
    worst_roll = std::max(worst_roll, std::abs(elevationDeg(odom, 0) - elevationDeg(truth, 0)));
    assumed_pitch = std::max(
        assumed_pitch,
        std::abs(elevationDeg(assumed.odomTCamera(out.tracking.odom_T_camera).linear(), 2) -
                 elevationDeg(truth, 2)));
  }
  std::printf(
      "ground level after %d frames: worst pitch error %.2f deg, roll %.2f deg (taken "
      "as level: %.2f deg)\n",
      known_at + 1, worst_pitch, worst_roll, assumed_pitch);
  EXPECT_LT(worst_pitch, 1.0);
  EXPECT_LT(worst_roll, 1.0);
  EXPECT_GT(assumed_pitch, 5.0) << "the drive's camera is tilted: the level assumption is off";
}

struct CovarianceFigures {
  int tracked = 0;
  double worst_nees = 0, first_variance = 0, last_variance = 0;
  std::vector<double> twist_nees;
};

TEST_F(PipelineOnTheDefaultDrive, ThePoseCovarianceGrowsWithTheDriftItMustCover) {
  // Dead reckoning drifts with the distance driven: the reported covariance must cover the
  // error of every frame (NEES inside the chi-square 99.9 % bound, 6 dof) and grow with the
  // way. Without the drift terms (the filters' covariance alone, one step's worth) it does not.
  // (Which also shows that the tracking parameters given to the constructor are the tracker's.)
  constexpr double kChi2Dof6P999 = 22.46;
  const Eigen::Isometry3d odom_T_world =
      tracking::initialOdomTCamera() * frame(0).pose.world_T_camera.inverse();
  auto run = [&](const TerrainPipelineParams& params) {
    TerrainPipeline pipeline(model_, params);
    FrameResult out;
    CovarianceFigures c;
    for (int i = 0; i < 40; ++i) {
      pipeline.process(frame(i).image, frame(i).pose.stamp, intrinsics(), out);
      const tracking::TrackingFrame& t = out.tracking;
      if (t.state != tracking::TrackingState::kTracking) continue;
      ++c.tracked;
      const Eigen::Isometry3d truth = odom_T_world * frame(i).pose.world_T_camera;
      const double nees = offline::evaluation::normalisedErrorSquared(
          offline::evaluation::poseError(truth, t.odom_T_camera), t.covariance);
      EXPECT_TRUE(std::isfinite(nees)) << "frame " << i << ": the pose covariance is not "
                                       << "positive definite";
      c.worst_nees = std::max(c.worst_nees, nees);
      // The true twist over the frame interval: v in odom, w in the camera frame.
      if (i > 0) {
        const Eigen::Isometry3d truth_prev = odom_T_world * frame(i - 1).pose.world_T_camera;
        const double dt = frame(i).pose.stamp - frame(i - 1).pose.stamp;
        const double twist_nees = offline::evaluation::normalisedErrorSquared(
            offline::evaluation::twistError(truth_prev, truth, dt, t.twist), t.twist_covariance);
        EXPECT_TRUE(std::isfinite(twist_nees)) << "frame " << i << ": the twist covariance";
        c.twist_nees.push_back(twist_nees);
      }
      const double variance = t.covariance.topLeftCorner<3, 3>().trace();
      if (c.first_variance == 0) c.first_variance = variance;
      c.last_variance = variance;
    }
    return c;
  };
  const CovarianceFigures with_drift = run(TerrainPipelineParams());
  TerrainPipelineParams filters_only;
  filters_only.tracking.drift_position_sigma_rel = 0;
  filters_only.tracking.drift_rotation_sigma_deg = 0;
  filters_only.tracking.drift_scale_sigma = 0;
  const CovarianceFigures without = run(filters_only);
  for (const auto& [name, c] :
       {std::pair{"with the drift", with_drift}, std::pair{"the filters' alone", without}}) {
    std::printf(
        "pose covariance %s over %d tracked frames: worst NEES %.2f (bound %.2f), position "
        "variance %.2g m^2 at the first, %.2g m^2 at the last\n",
        name, c.tracked, c.worst_nees, kChi2Dof6P999, c.first_variance, c.last_variance);
  }
  ASSERT_GE(with_drift.tracked, 35);
  EXPECT_LT(with_drift.worst_nees, kChi2Dof6P999);
  EXPECT_GT(with_drift.last_variance, 4 * with_drift.first_variance)
      << "the covariance does not grow with the way";
  // The filters' covariance alone shrinks as measurements come in (measured: 0.006 -> 0.0033
  // m^2, worst NEES 13.5 over these 40 frames, median 54.5 over the drive's 240).
  EXPECT_LT(without.last_variance, without.first_variance)
      << "the filters' covariance grows by itself: the drift terms may count twice";
  EXPECT_GT(without.worst_nees, 2 * with_drift.worst_nees);
  // The twist's: inside the 95 % bound (12.59) for most frames, and not far below it either
  // (the filters' own covariance gave a median of 0.039 over the drive).
  std::vector<double> twist = with_drift.twist_nees;
  ASSERT_FALSE(twist.empty());
  std::sort(twist.begin(), twist.end());
  const double median = twist[twist.size() / 2];
  const double inside =
      static_cast<double>(std::upper_bound(twist.begin(), twist.end(), 12.59) - twist.begin()) /
      twist.size();
  std::printf("twist NEES over the same frames: median %.2f, %.0f %% inside the 95 %% bound\n",
              median, 100 * inside);
  EXPECT_GE(inside, 0.9);
  EXPECT_GT(median, 0.5) << "the twist covariance is far larger than its error";
}

}  // namespace
}  // namespace ir_terrain::pipeline
