// Renders one frame of the IR drive by casting a ray through the centre of every pixel (through
// the lens' distortion when the intrinsics have one): the IR image (through the sensor model) and
// the exact ground-truth label image (CV_8UC1, values of TerrainClass, 0 for sky).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/stamped_pose.h"
#include "ir_terrain/offline/simulation/ir_appearance.h"
#include "ir_terrain/offline/simulation/sensor_model.h"
#include "ir_terrain/offline/simulation/terrain_world.h"

namespace ir_terrain::offline::simulation {

struct RenderParams {
  double max_range_m = 300;  ///< rays that hit nothing closer see the sky
};

class IrRenderer {
 public:
  IrRenderer(const TerrainWorld& world, const IrAppearance& appearance, const SensorModel& sensor,
             const common::CameraIntrinsics& intrinsics, const RenderParams& params = {});

  /// Renders the frame seen from `pose`; `seconds` since the start drives the sensor's drift.
  /// Rows are rendered in parallel (cv::parallel_for_); the result does not depend on threads.
  void render(const Eigen::Isometry3d& world_T_camera, int frame_index, double seconds,
              cv::Mat& image, cv::Mat& labels);

  /// The radiance image of the last render (CV_32F, before the sensor).
  const cv::Mat& radiance() const { return radiance_; }

 private:
  const TerrainWorld& world_;
  const IrAppearance& appearance_;
  const SensorModel& sensor_;
  common::CameraIntrinsics intrinsics_;
  std::vector<cv::Point2f> ideal_pixels_;  // per pixel, row-major; empty without distortion
  RenderParams params_;
  cv::Mat radiance_;
};

}  // namespace ir_terrain::offline::simulation
