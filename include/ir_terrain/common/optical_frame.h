// The camera's optical frame (REP-103: z forward, x right, y down) in a body frame (REP-103:
// x forward, y left, z up): the rotation every level camera pose starts from.
#pragma once

#include <Eigen/Core>

namespace ir_terrain::common {

/// body_R_optical: x_opt = -y_body, y_opt = -z_body, z_opt = x_body.
inline Eigen::Matrix3d bodyROptical() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

}  // namespace ir_terrain::common
