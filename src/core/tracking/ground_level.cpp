#include "ir_terrain/tracking/ground_level.h"

#include <cmath>

#include "ir_terrain/common/angles.h"

namespace ir_terrain::tracking {

void GroundLevel::add(const Eigen::Vector3d& ground_up) {
  if (known_ || !(ground_up.squaredNorm() > 0) || !ground_up.allFinite()) return;
  if (fits_.size() == kMaxFits) fits_.erase(fits_.begin());
  fits_.push_back(ground_up.normalized());
  // The fits near each one, their mean refined once: the largest group that agrees decides.
  const double cos_max = std::cos(kMaxDisagreementDeg * common::kDeg);
  for (const Eigen::Vector3d& centre : fits_) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& f : fits_) {
      if (f.dot(centre) >= cos_max) sum += f;
    }
    const Eigen::Vector3d mean = sum.normalized();
    int agreeing = 0;
    Eigen::Vector3d agreeing_sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& f : fits_) {
      if (f.dot(mean) >= cos_max) {
        ++agreeing;
        agreeing_sum += f;
      }
    }
    if (agreeing >= kSamples) {
      up_ = agreeing_sum.normalized();
      known_ = true;
      return;
    }
  }
}

}  // namespace ir_terrain::tracking
