#include "ir_terrain/tracking/ground_level.h"

#include <cmath>

#include "ir_terrain/common/angles.h"

namespace ir_terrain::tracking {

void GroundLevel::add(const Eigen::Vector3d& ground_up) {
  if (known() || !(ground_up.squaredNorm() > 0) || !ground_up.allFinite()) return;
  const Eigen::Vector3d u = ground_up.normalized();
  if (samples_ > 0 && u.dot(sum_.normalized()) < std::cos(kMaxDisagreementDeg * common::kDeg)) {
    return;  // a plane fitted to something else (a slope, a bank): the others decide
  }
  sum_ += u;
  ++samples_;
}

Eigen::Vector3d GroundLevel::up() const {
  return known() ? Eigen::Vector3d(sum_.normalized()) : Eigen::Vector3d::UnitZ();
}

}  // namespace ir_terrain::tracking
