// A rigid pose with a time stamp. `world_T_camera` maps points from the camera's optical frame
// (REP-103: z forward, x right, y down) into the world frame; translation in metres.
#pragma once

#include <Eigen/Geometry>

namespace ir_terrain::common {

struct StampedPose {
  double stamp = 0.0;  ///< seconds (ROS time as a double)
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
};

}  // namespace ir_terrain::common
