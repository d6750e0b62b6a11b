// The cross-product matrix of the tracking code's rotation and pose Jacobians: skew(v) w = v x w.
#pragma once

#include <Eigen/Core>

namespace ir_terrain::tracking::detail {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

}  // namespace ir_terrain::tracking::detail
