// Input checks shared by the pose filters (internal to the core library).
#pragma once

#include <Eigen/Core>

namespace ir_terrain::tracking::detail {

/// Throws InvalidInput "<where>: time t = <t> is not finite" unless t is finite.
void requireFiniteTime(double t, const char* where);

/// Throws InvalidInput "<where>: filter is not initialized" unless `initialized`.
void requireInitialized(bool initialized, const char* where);

/// The step from the filter's time to t, checked: initialised, t finite and not before `time`.
double checkedTimeStep(bool initialized, double t, double time, const char* where);

/// A measurement covariance: finite, symmetric to rounding and positive definite, else
/// InvalidInput naming `name` and `where`. Returns its symmetrised copy.
Eigen::Matrix3d checkedCovariance(const Eigen::Matrix3d& R, const char* name, const char* where);

}  // namespace ir_terrain::tracking::detail
