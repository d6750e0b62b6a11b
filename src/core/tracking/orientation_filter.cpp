#include "ir_terrain/tracking/orientation_filter.h"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "filter_checks.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "skew.h"

namespace ir_terrain::tracking {

namespace {

using detail::checkedCovariance;
using detail::requireFiniteTime;
using detail::skew;

// Right Jacobian of SO(3): J_r(phi) = I - (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2.
Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& phi) {
  const double t2 = phi.squaredNorm();
  double a, b;
  if (t2 < 1e-8) {
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    a = (1.0 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  const Eigen::Matrix3d K = skew(phi);
  return Eigen::Matrix3d::Identity() - a * K + b * K * K;
}

// Checks a rotation-vector covariance and returns its symmetrised copy.
Eigen::Quaterniond checkedQuaternion(const Eigen::Quaterniond& q, const char* where) {
  if (!q.coeffs().allFinite())
    throw common::InvalidInput(std::string(where) + ": quaternion has NaN/Inf entries");
  const double n = q.norm();
  if (!(n > 1e-9))
    throw common::InvalidInput(std::string(where) +
                               ": quaternion norm = " + common::formatValue(n) + ": must be > 0");
  return Eigen::Quaterniond(q.coeffs() / n);
}

}  // namespace

Eigen::Quaterniond quaternionExp(const Eigen::Vector3d& phi) {
  const double t2 = phi.squaredNorm();
  double c, s;  // cos(t/2), sin(t/2)/t
  if (t2 < 1e-8) {
    c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
    s = 0.5 - t2 / 48.0;
  } else {
    const double t = std::sqrt(t2);
    c = std::cos(0.5 * t);
    s = std::sin(0.5 * t) / t;
  }
  Eigen::Quaterniond q(c, s * phi.x(), s * phi.y(), s * phi.z());
  q.normalize();
  return q;
}

Eigen::Vector3d quaternionLog(const Eigen::Quaterniond& q_in) {
  Eigen::Vector4d c = q_in.coeffs() / q_in.norm();  // x, y, z, w
  if (c.w() < 0.0) c = -c;
  const Eigen::Vector3d v = c.head<3>();
  const double n = v.norm(), w = c.w();
  double f;  // angle / n
  if (n < 1e-6 && w > 0.5) {
    f = 2.0 / w * (1.0 - n * n / (3.0 * w * w));
  } else {
    f = 2.0 * std::atan2(n, w) / n;
  }
  return f * v;
}

double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return quaternionLog(a.conjugate() * b).norm();
}

void OrientationFilterParams::validate() const {
  common::requirePositive("OrientationFilterParams", "angular_accel_noise", angular_accel_noise);
  common::requirePositive("OrientationFilterParams", "initial_rate_sigma", initial_rate_sigma);
  common::requirePositive("OrientationFilterParams", "measurement_sigma", measurement_sigma);
}

OrientationFilter::OrientationFilter(const OrientationFilterParams& params) : params_(params) {
  params_.validate();
}

void OrientationFilter::reset() {
  initialized_ = false;
  time_ = 0.0;
  q_.setIdentity();
  w_.setZero();
  P_.setIdentity();
}

void OrientationFilter::initialize(const Eigen::Quaterniond& q, const Eigen::Matrix3d& R3,
                                   double t) {
  const char* where = "OrientationFilter::initialize";
  requireFiniteTime(t, where);
  const Eigen::Quaterniond qn = checkedQuaternion(q, where);
  const Eigen::Matrix3d Rs = checkedCovariance(R3, "R3", where);
  q_ = qn;
  w_.setZero();
  P_.setZero();
  P_.topLeftCorner<3, 3>() = Rs;
  const double sw = params_.initial_rate_sigma;
  P_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * (sw * sw);
  time_ = t;
  initialized_ = true;
}

void OrientationFilter::requireInitialized(const char* where) const {
  detail::requireInitialized(initialized_, where);
}

double OrientationFilter::checkedDt(double t, const char* where) const {
  return detail::checkedTimeStep(initialized_, t, time_, where);
}

void OrientationFilter::propagate(double dt, Eigen::Quaterniond& q, Matrix6d& P) const {
  if (dt <= 0.0) return;
  const Eigen::Vector3d phi = w_ * dt;
  const Eigen::Quaterniond dq = quaternionExp(phi);
  q = q * dq;
  q.normalize();

  Matrix6d F = Matrix6d::Identity();
  F.topLeftCorner<3, 3>() = dq.toRotationMatrix().transpose();
  F.topRightCorner<3, 3>() = rightJacobian(phi) * dt;
  const double qs = params_.angular_accel_noise * params_.angular_accel_noise;
  Matrix6d Q = Matrix6d::Zero();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Q.topLeftCorner<3, 3>() = (qs * dt * dt * dt / 3.0) * I;
  Q.topRightCorner<3, 3>() = (qs * dt * dt / 2.0) * I;
  Q.bottomLeftCorner<3, 3>() = (qs * dt * dt / 2.0) * I;
  Q.bottomRightCorner<3, 3>() = (qs * dt) * I;
  const Matrix6d Pn = F * P * F.transpose() + Q;
  P = 0.5 * (Pn + Pn.transpose());
}

void OrientationFilter::predict(double t) {
  const double dt = checkedDt(t, "OrientationFilter::predict");
  propagate(dt, q_, P_);
  time_ = t;
}

Eigen::Vector3d OrientationFilter::innovation(const Eigen::Quaterniond& q_meas) const {
  const char* where = "OrientationFilter::innovation";
  requireInitialized(where);
  Eigen::Quaterniond qm = checkedQuaternion(q_meas, where);
  // Sign ambiguity: bring q_meas into the hemisphere of q so that q^-1 ⊗ q_meas has w >= 0.
  if (q_.coeffs().dot(qm.coeffs()) < 0.0) qm.coeffs() = -qm.coeffs();
  return quaternionLog(q_.conjugate() * qm);
}

void OrientationFilter::update(const Eigen::Quaterniond& q_meas, const Eigen::Matrix3d& R3) {
  const char* where = "OrientationFilter::update";
  requireInitialized(where);
  checkedQuaternion(q_meas, where);
  const Eigen::Matrix3d Rs = checkedCovariance(R3, "R3", where);
  const Eigen::Vector3d r = innovation(q_meas);

  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + Rs;
  Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success)
    throw common::InvalidInput(std::string(where) +
                               ": innovation covariance is not positive definite");
  const Eigen::Matrix<double, 3, 6> HP = P_.topRows<3>();
  const Eigen::Matrix<double, 6, 3> K = llt.solve(HP).transpose();
  const Eigen::Matrix<double, 6, 1> dx = K * r;

  // Joseph form on the error state.
  Matrix6d IKH = Matrix6d::Identity();
  IKH.leftCols<3>() -= K;
  Matrix6d Pn = IKH * P_ * IKH.transpose() + K * Rs * K.transpose();

  // Inject the error into the nominal state, then reset the error covariance.
  const Eigen::Vector3d dtheta = dx.head<3>();
  q_ = q_ * quaternionExp(dtheta);
  q_.normalize();
  w_ += dx.tail<3>();
  Matrix6d G = Matrix6d::Identity();
  G.topLeftCorner<3, 3>() -= 0.5 * skew(dtheta);
  Pn = G * Pn * G.transpose();
  P_ = 0.5 * (Pn + Pn.transpose());
}

void OrientationFilter::update(const Eigen::Quaterniond& q_meas) {
  const double s = params_.measurement_sigma;
  update(q_meas, Eigen::Matrix3d::Identity() * (s * s));
}

Eigen::Quaterniond OrientationFilter::orientation() const {
  requireInitialized("OrientationFilter::orientation");
  return q_;
}

Eigen::Vector3d OrientationFilter::angularVelocity() const {
  requireInitialized("OrientationFilter::angularVelocity");
  return w_;
}

OrientationFilter::Matrix6d OrientationFilter::covariance() const {
  requireInitialized("OrientationFilter::covariance");
  return P_;
}

Eigen::Quaterniond OrientationFilter::predictedOrientation(double t) const {
  const double dt = checkedDt(t, "OrientationFilter::predictedOrientation");
  Eigen::Quaterniond q = q_;
  if (dt > 0.0) {
    q = q * quaternionExp(w_ * dt);
    q.normalize();
  }
  return q;
}

Eigen::Matrix3d OrientationFilter::predictedOrientationCovariance(double t) const {
  const double dt = checkedDt(t, "OrientationFilter::predictedOrientationCovariance");
  Eigen::Quaterniond q = q_;
  Matrix6d P = P_;
  propagate(dt, q, P);
  return P.topLeftCorner<3, 3>();
}

double OrientationFilter::mahalanobis2(const Eigen::Quaterniond& q_meas,
                                       const Eigen::Matrix3d& R3) const {
  const char* where = "OrientationFilter::mahalanobis2";
  requireInitialized(where);
  const Eigen::Matrix3d S = P_.topLeftCorner<3, 3>() + checkedCovariance(R3, "R3", where);
  Eigen::LLT<Eigen::Matrix3d> llt(S);
  if (llt.info() != Eigen::Success)
    throw common::InvalidInput(std::string(where) +
                               ": innovation covariance is not positive definite");
  const Eigen::Vector3d r = innovation(q_meas);
  return r.dot(llt.solve(r));
}

}  // namespace ir_terrain::tracking
