#include "ir_terrain/tracking/pose_filter.h"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "filter_checks.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::tracking {

namespace {

using detail::requireFiniteTime;

std::string num(double v) {
  return common::formatValue(v);
}

const PoseFilterParams& validated(const PoseFilterParams& p) {
  p.validate();
  return p;
}

// Checks the whole measurement before anything is changed, so that the sub-filters cannot throw
// half-way through an update.
void checkMeasurement(const Eigen::Isometry3d& T, const Eigen::Matrix<double, 6, 6>& cov,
                      const char* where) {
  if (!T.matrix().allFinite())
    throw common::InvalidInput(std::string(where) + ": measured pose has NaN/Inf entries");
  const Eigen::Matrix3d R = T.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-5 || R.determinant() < 0.0)
    throw common::InvalidInput(std::string(where) +
                               ": measured pose rotation is not a rotation (|R^T R - I| = " +
                               num(ortho) + ", det = " + num(R.determinant()) + ")");
  if (!cov.allFinite())
    throw common::InvalidInput(std::string(where) + ": covariance has NaN/Inf entries");
  const double scale = cov.cwiseAbs().maxCoeff();
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw common::InvalidInput(std::string(where) + ": covariance is not symmetric");
  const char* names[2] = {"position", "rotation"};
  for (int b = 0; b < 2; ++b) {
    const Eigen::Matrix3d B = cov.block<3, 3>(3 * b, 3 * b);
    Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (B + B.transpose()));
    if (llt.info() != Eigen::Success || !(B.diagonal().minCoeff() > 0.0))
      throw common::InvalidInput(std::string(where) + ": " + names[b] +
                                 " block of the covariance is not positive definite (diagonal " +
                                 num(B(0, 0)) + ", " + num(B(1, 1)) + ", " + num(B(2, 2)) + ")");
  }
}

}  // namespace

void PoseFilterParams::validate() const {
  try {
    position.validate();
  } catch (const common::InvalidParameter& e) {
    throw common::InvalidParameter(std::string("PoseFilterParams.position: ") + e.what());
  }
  try {
    orientation.validate();
  } catch (const common::InvalidParameter& e) {
    throw common::InvalidParameter(std::string("PoseFilterParams.orientation: ") + e.what());
  }
  common::requireParameter(gate_chi2 > 0.0, "PoseFilterParams", "gate_chi2", gate_chi2,
                           "must be > 0 (+inf disables gating)");
  common::requireParameter(max_dt > 0.0, "PoseFilterParams", "max_dt", max_dt,
                           "must be > 0 s (+inf disables the gap reset)");
  common::requireParameter(warmup_updates >= 0, "PoseFilterParams", "warmup_updates",
                           warmup_updates, "must be >= 0");
}

PoseFilter::PoseFilter(const PoseFilterParams& params)
    : params_(validated(params)), position_(params.position), orientation_(params.orientation) {}

void PoseFilter::clearState() {
  position_.reset();
  orientation_.reset();
  initialized_ = false;
  last_accepted_time_ = 0.0;
  updates_since_init_ = 0;
}

void PoseFilter::reset() {
  clearState();
  rejected_ = 0;
}

void PoseFilter::initializeFrom(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                                const Matrix6d& cov) {
  position_.initialize(p, cov.topLeftCorner<3, 3>(), t);
  orientation_.initialize(q, cov.bottomRightCorner<3, 3>(), t);
  initialized_ = true;
  last_accepted_time_ = t;
  updates_since_init_ = 0;
}

PoseFilter::Update PoseFilter::update(double t, const Eigen::Isometry3d& world_T_camera_measured,
                                      const Matrix6d& cov) {
  const char* where = "PoseFilter::update";
  requireFiniteTime(t, where);
  checkMeasurement(world_T_camera_measured, cov, where);
  const Eigen::Vector3d p = world_T_camera_measured.translation();
  const Eigen::Quaterniond q = Eigen::Quaterniond(world_T_camera_measured.linear()).normalized();
  const Matrix6d c = 0.5 * (cov + cov.transpose());

  if (!initialized_) {
    initializeFrom(t, p, q, c);
    return Update::kInitialized;
  }
  if (t < time() || t - last_accepted_time_ > params_.max_dt) {
    clearState();
    initializeFrom(t, p, q, c);
    return Update::kResetTimeJump;
  }

  position_.predict(t);
  orientation_.predict(t);
  const Eigen::Matrix3d Rp = c.topLeftCorner<3, 3>(), Rr = c.bottomRightCorner<3, 3>();
  const double d2 = position_.mahalanobis2(p, Rp) + orientation_.mahalanobis2(q, Rr);
  if (updates_since_init_ >= params_.warmup_updates && d2 > params_.gate_chi2) {
    ++rejected_;
    return Update::kRejectedOutlier;
  }
  position_.update(p, Rp);
  orientation_.update(q, Rr);
  last_accepted_time_ = t;
  ++updates_since_init_;
  return Update::kAccepted;
}

void PoseFilter::predictTo(double t) {
  requireFiniteTime(t, "PoseFilter::predictTo");
  if (!initialized_) return;
  if (t < time() || t - last_accepted_time_ > params_.max_dt) {
    clearState();
    return;
  }
  position_.predict(t);
  orientation_.predict(t);
}

Eigen::Isometry3d PoseFilter::estimate() const {
  if (!initialized_) throw common::InvalidInput("PoseFilter::estimate: filter is not initialized");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = orientation_.orientation().toRotationMatrix();
  T.translation() = position_.position();
  return T;
}

Eigen::Isometry3d PoseFilter::predict(double t) const {
  if (!initialized_) throw common::InvalidInput("PoseFilter::predict: filter is not initialized");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = orientation_.predictedOrientation(t).toRotationMatrix();
  T.translation() = position_.predictedPosition(t);
  return T;
}

namespace {

// The two sub-filters are independent: their covariances sit on the diagonal.
PoseFilter::Matrix6d blockDiagonal(const Eigen::Matrix3d& position,
                                   const Eigen::Matrix3d& rotation) {
  PoseFilter::Matrix6d C = PoseFilter::Matrix6d::Zero();
  C.topLeftCorner<3, 3>() = position;
  C.bottomRightCorner<3, 3>() = rotation;
  return C;
}

}  // namespace

PoseFilter::Matrix6d PoseFilter::covariance() const {
  detail::requireInitialized(initialized_, "PoseFilter::covariance");
  return blockDiagonal(position_.covariance().topLeftCorner<3, 3>(),
                       orientation_.covariance().topLeftCorner<3, 3>());
}

PoseFilter::Matrix6d PoseFilter::predictedCovariance(double t) const {
  detail::requireInitialized(initialized_, "PoseFilter::predictedCovariance");
  return blockDiagonal(position_.predictedPositionCovariance(t),
                       orientation_.predictedOrientationCovariance(t));
}

PoseFilter::Matrix6d PoseFilter::twistCovariance() const {
  detail::requireInitialized(initialized_, "PoseFilter::twistCovariance");
  return blockDiagonal(position_.covariance().bottomRightCorner<3, 3>(),
                       orientation_.covariance().bottomRightCorner<3, 3>());
}

PoseFilter::Vector6d PoseFilter::twist() const {
  if (!initialized_) throw common::InvalidInput("PoseFilter::twist: filter is not initialized");
  Vector6d v;
  v.head<3>() = position_.velocity();
  v.tail<3>() = orientation_.angularVelocity();
  return v;
}

}  // namespace ir_terrain::tracking
