// Linear Kalman filter for the camera position with a constant-velocity motion model.
//
// State x = [p; v]: p = camera position in the world ("odom") frame in metres, v = its velocity in
// the world frame in m/s. Covariance P (6x6) in the same order.
//
// Motion model: p(t + dt) = p(t) + v(t) dt, v(t + dt) = v(t), driven by a continuous white-noise
// acceleration a(t) with spectral density q = accel_noise^2 (per axis, axes independent). The
// discretised process noise over dt is exactly
//   Q = q * [ dt^3/3 I   dt^2/2 I ]
//           [ dt^2/2 I   dt     I ]
// (so accel_noise is the standard deviation of the velocity change over 1 s, in m/s / sqrt(s)).
//
// Measurement model: z = p + n, n ~ N(0, R), R given per update (3x3 symmetric positive
// definite) or isotropic measurement_sigma^2 I. The update uses the Joseph form and symmetrises P,
// so P stays symmetric positive definite.
//
// Time: the filter carries the absolute time (seconds) of its state. predict(t) moves it forward;
// t < time() throws InvalidInput (the caller decides whether to reset, see PoseFilter).
// All inputs are checked: NaN/Inf values, non-PD covariances and calls before initialize() throw
// InvalidInput without changing the state.
#pragma once

#include <Eigen/Core>

namespace ir_terrain::tracking {

struct PositionFilterParams {
  /// sigma_a, m/s^2 (spectral density q = sigma_a^2 of the white acceleration). Must be > 0.
  double accel_noise = 2.0;
  /// Standard deviation of each velocity component at initialize(), m/s. Must be > 0.
  double initial_velocity_sigma = 5.0;
  /// Standard deviation of each position component for update(z) without a covariance, m. > 0.
  double measurement_sigma = 0.05;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

class PositionFilter {
 public:
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  /// Throws InvalidParameter for invalid params.
  explicit PositionFilter(const PositionFilterParams& params = PositionFilterParams());

  const PositionFilterParams& params() const { return params_; }
  bool initialized() const { return initialized_; }
  /// Back to the uninitialised state.
  void reset();

  /// Starts the filter at position p (covariance R) and zero velocity (covariance
  /// initial_velocity_sigma^2 I) at time t.
  void initialize(const Eigen::Vector3d& p, const Eigen::Matrix3d& R, double t);

  /// Propagates the state to the absolute time t >= time(). t == time() is a no-op.
  void predict(double t);
  /// Fuses a position measurement z with covariance R at the current time.
  void update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R);
  /// Same with R = measurement_sigma^2 I.
  void update(const Eigen::Vector3d& z);

  Eigen::Vector3d position() const;
  Eigen::Vector3d velocity() const;
  Matrix6d covariance() const;
  /// Time of the state, s (0 before initialize()). The other accessors throw InvalidInput before
  /// initialize().
  double time() const;

  /// Position / its covariance predicted at t >= time(), without changing the filter.
  Eigen::Vector3d predictedPosition(double t) const;
  Eigen::Matrix3d predictedPositionCovariance(double t) const;

  /// Squared Mahalanobis distance of the innovation z - p at the current time:
  /// (z - p)^T (P_pp + R)^-1 (z - p); chi-square with 3 degrees of freedom for a consistent filter.
  double mahalanobis2(const Eigen::Vector3d& z, const Eigen::Matrix3d& R) const;

 private:
  void requireInitialized(const char* where) const;
  double checkedDt(double t, const char* where) const;
  void propagate(double dt, Eigen::Matrix<double, 6, 1>& x, Matrix6d& P) const;

  PositionFilterParams params_;
  bool initialized_ = false;
  double time_ = 0.0;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  Matrix6d P_ = Matrix6d::Identity();
};

}  // namespace ir_terrain::tracking
