// The pipeline on a drive seen through a distorting lens (a wide thermal lens: barrel distortion
// and a little tangential, camera_info's D): with the distortion in the intrinsics, the pose is
// as good as on the same drive through a pinhole; without it, it is not. The figures are
// measured against the simulator's ground truth with the shipped model (shipped_model.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "shipped_model.h"

namespace ir_terrain::pipeline {
namespace {

using offline::simulation::DefaultDrive;
using offline::simulation::DriveSimulation;

constexpr int kFrames = 20;

// k1 k2 p1 p2 k3: the image's corners are 41 px from their ideal pixels (measured below).
const std::vector<double> kLens = {-0.25, 0.08, 0.001, -0.0015, 0.0};

struct PoseErrors {
  double worst_rotation_deg = 0;  ///< of odom_T_camera against the truth, from the first frame
  double final_position_m = 0;    ///< at the last frame
  double path_m = 0;              ///< the true path's length
  int measured = 0;               ///< frames with a measured relative pose
};

// Runs the first kFrames of `sim` through a pipeline given `intrinsics`.
PoseErrors trackDrive(DriveSimulation& sim, const common::CameraIntrinsics& intrinsics) {
  TerrainPipeline pipeline(test::shippedModel());
  FrameResult out;
  PoseErrors e;
  Eigen::Isometry3d first_inverse = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d odom_T_first = Eigen::Isometry3d::Identity();
  Eigen::Vector3d last_position = Eigen::Vector3d::Zero();
  cv::Mat image, labels;
  common::StampedPose truth;
  for (int i = 0; i < kFrames; ++i) {
    sim.renderFrame(i, image, labels, truth);
    pipeline.process(image, truth.stamp, intrinsics, out);
    if (i == 0) {
      first_inverse = truth.world_T_camera.inverse();
      odom_T_first = out.tracking.odom_T_camera;
    } else {
      e.path_m += (truth.world_T_camera.translation() - last_position).norm();
    }
    last_position = truth.world_T_camera.translation();
    if (out.tracking.pose_measured) ++e.measured;
    // Both relative to the first frame: the truth's and the estimate's camera motion.
    const Eigen::Isometry3d true_motion = first_inverse * truth.world_T_camera;
    const Eigen::Isometry3d motion = odom_T_first.inverse() * out.tracking.odom_T_camera;
    const Eigen::AngleAxisd rotation_error(true_motion.linear().transpose() * motion.linear());
    e.worst_rotation_deg =
        std::max(e.worst_rotation_deg, common::toDegrees(rotation_error.angle()));
    e.final_position_m = (motion.translation() - true_motion.translation()).norm();
  }
  return e;
}

void print(const char* what, const PoseErrors& e) {
  std::printf(
      "%-28s worst rotation error %.2f deg, final position error %.3f m of %.2f m, %d of "
      "%d frames measured\n",
      what, e.worst_rotation_deg, e.final_position_m, e.path_m, e.measured, kFrames);
}

TEST(PipelineOnADistortedDrive, TracksAsWellAsThroughAPinholeWhenTheIntrinsicsHaveTheLens) {
  offline::simulation::SimulationParams pinhole_params = DefaultDrive::params();
  offline::simulation::SimulationParams lens_params = pinhole_params;
  lens_params.intrinsics.distortion = kLens;
  DriveSimulation pinhole(pinhole_params), lens(lens_params);
  ASSERT_TRUE(lens.intrinsics().distorted());

  // The lens is strong enough to matter: the far corner's ideal pixel is well off the image's.
  const common::CameraIntrinsics& k = lens.intrinsics();
  std::vector<cv::Point2f> corner = {{0.0f, 0.0f}};
  k.toIdealPixels(corner, corner);
  const double corner_shift = std::hypot(corner[0].x, corner[0].y);
  EXPECT_GT(corner_shift, 20.0);

  const PoseErrors reference = trackDrive(pinhole, pinhole.intrinsics());
  const PoseErrors with_lens = trackDrive(lens, lens.intrinsics());
  common::CameraIntrinsics lens_ignored = lens.intrinsics();
  lens_ignored.distortion.assign(5, 0.0);
  const PoseErrors ignored = trackDrive(lens, lens_ignored);
  std::printf("lens: the image's corner is %.1f px from its ideal pixel\n", corner_shift);
  print("pinhole drive:", reference);
  print("distorted drive, D used:", with_lens);
  print("distorted drive, D ignored:", ignored);

  // As good as the pinhole: within a third and a small floor of the same drive's errors.
  EXPECT_GE(with_lens.measured, reference.measured - 2);
  EXPECT_LE(with_lens.worst_rotation_deg, 1.35 * reference.worst_rotation_deg + 0.2);
  EXPECT_LE(with_lens.final_position_m,
            1.35 * reference.final_position_m + 0.03 * reference.path_m);
  // And the lens matters: ignoring it is clearly worse (else this test could not fail).
  EXPECT_GT(std::max(ignored.worst_rotation_deg / std::max(with_lens.worst_rotation_deg, 0.05),
                     ignored.final_position_m / std::max(with_lens.final_position_m, 0.01)),
            1.5)
      << "the distorted drive tracks as well without its D: the test's lens is too weak";
}

}  // namespace
}  // namespace ir_terrain::pipeline
