// Camera pose filter: a PositionFilter (constant velocity, world frame) and an OrientationFilter
// (constant body rate, error-state EKF) run side by side on a 6-dof pose measurement, with
// innovation gating and automatic resets on time jumps.
//
// Conventions: world_T_camera maps camera-frame points into the world ("odom") frame. Pose
// covariances (input and output) are 6x6 over [position (world frame, m); rotation vector
// (CAMERA frame, rad)], the rotation error being q_true = q ⊗ Exp(dtheta). twist() is
// [v (world frame, m/s); w (camera frame, rad/s)].
//
// The two sub-filters are independent: the position-rotation cross terms of a measurement
// covariance are ignored (only its two diagonal 3x3 blocks are used), and covariance() is block
// diagonal.
//
// update(t, pose, cov):
//  1. NaN/Inf anywhere, a non-finite t, a linear part that is not a rotation (|R^T R - I| > 1e-6,
//     det < 0) or a covariance block that is not symmetric positive definite: InvalidInput, the
//     state is untouched.
//  2. Not initialised: initialise from the measurement (zero twist) -> kInitialized.
//  3. t < time() (time went backwards) or t - (time of the last accepted measurement) > max_dt:
//     reset and re-initialise from the measurement -> kResetTimeJump. Measuring the gap from the
//     last accepted measurement means that a long tracking loss bridged by predictTo(), or a
//     persistent jump of the measurements (e.g. a re-localisation) that keeps being gated out,
//     also ends in a re-initialisation after max_dt.
//  4. Predict both filters to t; d2 = position Mahalanobis^2 + orientation Mahalanobis^2
//     (chi-square with 6 dof). d2 > gate_chi2, once warmup_updates measurements have been fused
//     since the (re)initialisation: the measurement is discarded (the state stays predicted to
//     t), rejectedCount() is incremented -> kRejectedOutlier. Note that a consistent filter sees
//     d2 > 16 for ~1.4 % of true inliers.
//  5. Otherwise both filters are updated -> kAccepted.
//
// predictTo(t) (frame without measurement): no-op before initialisation; t < time() or a gap of
// more than max_dt since the last accepted measurement resets the filter (initialized() becomes
// false); otherwise both filters are propagated to t.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ir_terrain/tracking/orientation_filter.h"
#include "ir_terrain/tracking/position_filter.h"

namespace ir_terrain::tracking {

struct PoseFilterParams {
  PositionFilterParams position;
  OrientationFilterParams orientation;
  /// Gate on the 6-dof squared Mahalanobis distance (16 ~ 98.6 % of a chi-square with 6 dof).
  /// Must be > 0; +inf disables gating.
  double gate_chi2 = 16.0;
  /// Longest gap (s) since the last accepted measurement before the filter resets. Must be > 0;
  /// +inf disables the gap reset (time going backwards always resets).
  double max_dt = 1.0;
  /// Number of measurements after a (re)initialisation that are fused without gating. Right
  /// after initialisation the velocity / rate come from very few frames, and an inlier that the
  /// gate rejects then (chi-square tail) leaves an error that the prediction carries along, so
  /// the following inliers are rejected too until max_dt expires. Must be >= 0.
  int warmup_updates = 5;

  /// Throws InvalidParameter naming the field and value (sub-structs included).
  void validate() const;
};

class PoseFilter {
 public:
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  enum class Update { kInitialized, kAccepted, kRejectedOutlier, kResetTimeJump };

  /// Throws InvalidParameter for invalid params.
  explicit PoseFilter(const PoseFilterParams& params = PoseFilterParams());

  const PoseFilterParams& params() const { return params_; }

  /// Fuses a measured pose at time t (s); see the file comment for what happens.
  Update update(double t, const Eigen::Isometry3d& world_T_camera_measured, const Matrix6d& cov);
  /// Frame without a measurement: propagate to t (see the file comment).
  void predictTo(double t);

  /// Current estimate of world_T_camera. Throws InvalidInput if not initialised.
  Eigen::Isometry3d estimate() const;
  /// Pose predicted at t >= time() without changing the filter. Throws InvalidInput if not
  /// initialised or t < time().
  Eigen::Isometry3d predict(double t) const;
  /// 6x6 covariance [position; rotation vector] of estimate().
  Matrix6d covariance() const;
  /// 6x6 covariance [position; rotation vector] of predict(t).
  Matrix6d predictedCovariance(double t) const;
  /// [v (world, m/s); w (camera, rad/s)].
  Vector6d twist() const;
  /// 6x6 covariance of twist(): the velocity's (world) and the rate's (camera), block diagonal.
  Matrix6d twistCovariance() const;
  /// Time of the state, s (0 before initialisation).
  double time() const { return position_.time(); }

  bool initialized() const { return initialized_; }
  /// Uninitialised state, rejectedCount() back to 0.
  void reset();
  /// Measurements rejected by the gate since construction / reset() (automatic resets keep it).
  int rejectedCount() const { return rejected_; }

  const PositionFilter& positionFilter() const { return position_; }
  const OrientationFilter& orientationFilter() const { return orientation_; }

 private:
  void initializeFrom(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                      const Matrix6d& cov);
  void clearState();

  PoseFilterParams params_;
  PositionFilter position_;
  OrientationFilter orientation_;
  bool initialized_ = false;
  double last_accepted_time_ = 0.0;
  int updates_since_init_ = 0;
  int rejected_ = 0;
};

}  // namespace ir_terrain::tracking
