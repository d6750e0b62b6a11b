// Error-state (multiplicative) extended Kalman filter for the camera orientation.
//
// Nominal state: q = world_R_camera as a unit quaternion (rotates camera-frame vectors into the
// world frame) and w = angular velocity of the camera in the CAMERA (body) frame, rad/s.
// Error state (6): [dtheta; dw] with the true orientation q_true = q ⊗ Exp(dtheta) (a rotation
// vector in the camera frame, right/local perturbation) and w_true = w + dw. covariance() is the
// 6x6 covariance of this error state; its top-left 3x3 block is the orientation uncertainty as a
// camera-frame rotation vector, rad^2.
//
// Motion model (constant rate): q(t + dt) = q(t) ⊗ Exp(w dt), where Exp(phi) is the unit
// quaternion [cos(|phi|/2), sin(|phi|/2) phi/|phi|] (i.e. q ⊗ exp(w dt / 2) in the pure-quaternion
// exponential). Error propagation: dtheta' = Exp(w dt)^T dtheta + J_r(w dt) dt dw, dw' = dw,
// with J_r the right Jacobian of SO(3). Process noise: white angular acceleration (camera frame)
// with spectral density q = angular_accel_noise^2 per axis, discretised as
//   Q = q * [ dt^3/3 I   dt^2/2 I ]
//           [ dt^2/2 I   dt     I ]
// (exact for the linearised model with the rotation of the error over dt neglected inside Q).
//
// Measurement: a full orientation q_m = q_true ⊗ Exp(n), n ~ N(0, R3), R3 a 3x3 covariance of a
// CAMERA-frame rotation vector (rad^2). (A covariance C_w given about world axes converts as
// R3 = R^T C_w R with R = world_R_camera.) The innovation is r = Log(q^-1 ⊗ q_m) with H = [I 0];
// q_m and -q_m are the same rotation: q_m is first flipped into the hemisphere of q so that the
// innovation is the shortest rotation (|r| <= pi), making both signs give bit-identical results.
//
// Unit norm: the quaternion is renormalised after every propagation and every correction
// (q ⊗ Exp(dtheta)). Because the covariance lives in the 3-dof tangent space there is no
// redundant norm direction to project out; after a correction the error covariance is reset with
// G = I - [dtheta/2]x (the standard ESKF reset), and P is symmetrised after each step (Joseph-form
// update), so it stays symmetric positive definite.
//
// Inputs are checked: NaN/Inf, zero-norm quaternions, non-PD covariances, t < time() and calls
// before initialize() throw InvalidInput without changing the state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ir_terrain::tracking {

struct OrientationFilterParams {
  /// Standard deviation of the white angular acceleration, rad/s^2 (spectral density its square).
  /// Must be > 0.
  double angular_accel_noise = 3.0;
  /// Standard deviation of each angular-rate component at initialize(), rad/s. Must be > 0.
  double initial_rate_sigma = 1.0;
  /// Standard deviation of each rotation-vector component for update(q) without a covariance,
  /// rad. Must be > 0.
  double measurement_sigma = 0.01;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

/// Exp(phi): unit quaternion of the rotation vector phi (rad). Accurate for tiny |phi|.
Eigen::Quaterniond quaternionExp(const Eigen::Vector3d& phi);
/// Log(q): rotation vector (rad, |.| <= pi) of a unit quaternion; q and -q give the same result.
Eigen::Vector3d quaternionLog(const Eigen::Quaterniond& q);
/// Angle (rad, in [0, pi]) of the rotation a^-1 b; sign-agnostic.
double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

class OrientationFilter {
 public:
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// Throws InvalidParameter for invalid params.
  explicit OrientationFilter(const OrientationFilterParams& params = OrientationFilterParams());

  const OrientationFilterParams& params() const { return params_; }
  bool initialized() const { return initialized_; }
  /// Back to the uninitialised state.
  void reset();

  /// Starts at orientation q (normalised here; covariance R3 of the camera-frame rotation vector)
  /// with zero rate (covariance initial_rate_sigma^2 I) at time t.
  void initialize(const Eigen::Quaterniond& q, const Eigen::Matrix3d& R3, double t);

  /// Propagates to the absolute time t >= time(); t == time() is a no-op.
  void predict(double t);
  /// Fuses an orientation measurement (any norm > 0, either sign) at the current time.
  void update(const Eigen::Quaterniond& q_meas, const Eigen::Matrix3d& R3);
  /// Same with R3 = measurement_sigma^2 I.
  void update(const Eigen::Quaterniond& q_meas);

  /// Unit quaternion world_R_camera.
  Eigen::Quaterniond orientation() const;
  /// Camera-frame angular velocity, rad/s.
  Eigen::Vector3d angularVelocity() const;
  /// 6x6 covariance of the error state [dtheta (camera frame); dw].
  Matrix6d covariance() const;
  /// Time of the state, s (0 before initialize()). The other accessors throw InvalidInput before
  /// initialize().
  double time() const { return time_; }

  /// Orientation / its 3x3 rotation-vector covariance at t >= time(), without changing the filter.
  Eigen::Quaterniond predictedOrientation(double t) const;
  Eigen::Matrix3d predictedOrientationCovariance(double t) const;

  /// Camera-frame innovation r = Log(q^-1 ⊗ q_meas) at the current time (shortest rotation).
  Eigen::Vector3d innovation(const Eigen::Quaterniond& q_meas) const;
  /// Squared Mahalanobis distance r^T (P_thth + R3)^-1 r (chi-square, 3 dof, if consistent).
  double mahalanobis2(const Eigen::Quaterniond& q_meas, const Eigen::Matrix3d& R3) const;

 private:
  void requireInitialized(const char* where) const;
  double checkedDt(double t, const char* where) const;
  void propagate(double dt, Eigen::Quaterniond& q, Matrix6d& P) const;

  OrientationFilterParams params_;
  bool initialized_ = false;
  double time_ = 0.0;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();
  Matrix6d P_ = Matrix6d::Identity();
};

}  // namespace ir_terrain::tracking
