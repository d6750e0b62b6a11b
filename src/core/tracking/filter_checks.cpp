#include "filter_checks.h"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::tracking::detail {

void requireFiniteTime(double t, const char* where) {
  if (!std::isfinite(t)) {
    throw common::InvalidInput(std::string(where) + ": time t = " + common::formatValue(t) +
                               " is not finite");
  }
}

void requireInitialized(bool initialized, const char* where) {
  if (!initialized) throw common::InvalidInput(std::string(where) + ": filter is not initialized");
}

double checkedTimeStep(bool initialized, double t, double time, const char* where) {
  requireInitialized(initialized, where);
  requireFiniteTime(t, where);
  if (t < time) {
    throw common::InvalidInput(std::string(where) + ": t = " + common::formatValue(t) +
                               " is before the filter time " + common::formatValue(time));
  }
  return t - time;
}

Eigen::Matrix3d checkedCovariance(const Eigen::Matrix3d& R, const char* name, const char* where) {
  const std::string prefix = std::string(where) + ": covariance " + name;
  if (!R.allFinite()) throw common::InvalidInput(prefix + " has NaN/Inf entries");
  const double scale = R.cwiseAbs().maxCoeff();
  if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    throw common::InvalidInput(prefix + " is not symmetric");
  }
  const Eigen::Matrix3d S = 0.5 * (R + R.transpose());
  Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success || !(S.diagonal().minCoeff() > 0.0)) {
    throw common::InvalidInput(prefix + " is not positive definite (diagonal " +
                               common::formatValue(S(0, 0)) + ", " + common::formatValue(S(1, 1)) +
                               ", " + common::formatValue(S(2, 2)) + ")");
  }
  return S;
}

}  // namespace ir_terrain::tracking::detail
