#include "ir_terrain/tracking/position_filter.h"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "filter_checks.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::tracking {

namespace {

using detail::checkedCovariance;
using detail::requireFiniteTime;

}  // namespace

void PositionFilterParams::validate() const {
  common::requirePositive("PositionFilterParams", "accel_noise", accel_noise);
  common::requirePositive("PositionFilterParams", "initial_velocity_sigma", initial_velocity_sigma);
  common::requirePositive("PositionFilterParams", "measurement_sigma", measurement_sigma);
}

PositionFilter::PositionFilter(const PositionFilterParams& params) : params_(params) {
  params_.validate();
}

void PositionFilter::reset() {
  initialized_ = false;
  time_ = 0.0;
  x_.setZero();
  P_.setIdentity();
}

void PositionFilter::initialize(const Eigen::Vector3d& p, const Eigen::Matrix3d& R, double t) {
  const char* where = "PositionFilter::initialize";
  requireFiniteTime(t, where);
  if (!p.allFinite())
    throw common::InvalidInput(std::string(where) + ": position has NaN/Inf entries");
  const Eigen::Matrix3d Rs = checkedCovariance(R, "R", where);
  x_.head<3>() = p;
  x_.tail<3>().setZero();
  P_.setZero();
  P_.topLeftCorner<3, 3>() = Rs;
  const double sv = params_.initial_velocity_sigma;
  P_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (sv * sv);
  time_ = t;
  initialized_ = true;
}

void PositionFilter::requireInitialized(const char* where) const {
  detail::requireInitialized(initialized_, where);
}

double PositionFilter::checkedDt(double t, const char* where) const {
  return detail::checkedTimeStep(initialized_, t, time_, where);
}

void PositionFilter::propagate(double dt, Eigen::Matrix<double, 6, 1>& x, Matrix6d& P) const {
  if (dt <= 0.0) return;
  // x' = F x with F = [I dt*I; 0 I]; P' = F P F^T + Q, written block-wise.
  x.head<3>() += dt * x.tail<3>();
  const Eigen::Matrix3d Ppp = P.topLeftCorner<3, 3>();
  const Eigen::Matrix3d Ppv = P.topRightCorner<3, 3>();
  const Eigen::Matrix3d Pvv = P.bottomRightCorner<3, 3>();
  const double q = params_.accel_noise * params_.accel_noise;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d npp =
      Ppp + dt * (Ppv + Ppv.transpose()) + dt * dt * Pvv + (q * dt * dt * dt / 3.0) * I;
  Eigen::Matrix3d npv = Ppv + dt * Pvv + (q * dt * dt / 2.0) * I;
  Eigen::Matrix3d nvv = Pvv + (q * dt) * I;
  P.topLeftCorner<3, 3>() = 0.5 * (npp + npp.transpose());
  P.topRightCorner<3, 3>() = npv;
  P.bottomLeftCorner<3, 3>() = npv.transpose();
  P.bottomRightCorner<3, 3>() = 0.5 * (nvv + nvv.transpose());
}

void PositionFilter::predict(double t) {
  const double dt = checkedDt(t, "PositionFilter::predict");
  propagate(dt, x_, P_);
  time_ = t;
}

void PositionFilter::update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  const char* where = "PositionFilter::update";
  requireInitialized(where);
  if (!z.allFinite())
    throw common::InvalidInput(std::string(where) + ": measurement has NaN/Inf entries");
  const Eigen::Matrix3d Rs = checkedCovariance(R, "R", where);

  // H = [I 0]: S = P_pp + R, K = P H^T S^-1 = P.leftCols<3>() S^-1.
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + Rs;
  Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success)
    throw common::InvalidInput(std::string(where) +
                               ": innovation covariance is not positive definite");
  const Eigen::Matrix<double, 3, 6> PHt_T = P_.topRows<3>();  // (P H^T)^T = H P
  const Eigen::Matrix<double, 6, 3> K = llt.solve(PHt_T).transpose();
  const Eigen::Vector3d y = z - x_.head<3>();

  // Joseph form: P' = (I - K H) P (I - K H)^T + K R K^T.
  Matrix6d IKH = Matrix6d::Identity();
  IKH.leftCols<3>() -= K;
  Matrix6d Pn = IKH * P_ * IKH.transpose() + K * Rs * K.transpose();
  x_ += K * y;
  P_ = 0.5 * (Pn + Pn.transpose());
}

void PositionFilter::update(const Eigen::Vector3d& z) {
  const double s = params_.measurement_sigma;
  update(z, Eigen::Matrix3d::Identity() * (s * s));
}

Eigen::Vector3d PositionFilter::position() const {
  requireInitialized("PositionFilter::position");
  return x_.head<3>();
}

Eigen::Vector3d PositionFilter::velocity() const {
  requireInitialized("PositionFilter::velocity");
  return x_.tail<3>();
}

PositionFilter::Matrix6d PositionFilter::covariance() const {
  requireInitialized("PositionFilter::covariance");
  return P_;
}

double PositionFilter::time() const {
  return time_;
}

Eigen::Vector3d PositionFilter::predictedPosition(double t) const {
  const double dt = checkedDt(t, "PositionFilter::predictedPosition");
  return x_.head<3>() + dt * x_.tail<3>();
}

Eigen::Matrix3d PositionFilter::predictedPositionCovariance(double t) const {
  const double dt = checkedDt(t, "PositionFilter::predictedPositionCovariance");
  Eigen::Matrix<double, 6, 1> x = x_;
  Matrix6d P = P_;
  propagate(dt, x, P);
  return P.topLeftCorner<3, 3>();
}

double PositionFilter::mahalanobis2(const Eigen::Vector3d& z, const Eigen::Matrix3d& R) const {
  const char* where = "PositionFilter::mahalanobis2";
  requireInitialized(where);
  if (!z.allFinite())
    throw common::InvalidInput(std::string(where) + ": measurement has NaN/Inf entries");
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + checkedCovariance(R, "R", where);
  Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success)
    throw common::InvalidInput(std::string(where) +
                               ": innovation covariance is not positive definite");
  const Eigen::Vector3d y = z - x_.head<3>();
  return y.dot(llt.solve(y));
}

}  // namespace ir_terrain::tracking
