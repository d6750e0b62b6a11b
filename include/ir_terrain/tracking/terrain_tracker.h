// Feature tracking and camera pose prediction for the terrain pipeline. Per frame, in two steps
// around classification:
//
//  1. match():  predicts where the previous frame's features appear now (projection of their
//               3-D points with the predicted pose; rotation-only warp for features without a
//               point; their old position before there is a pose), matches the current features
//               to them (FeatureMatcher), and hands out track ids and ages;
//  2. finish(): estimates the relative pose from the matches (RelativePoseEstimator: F by a
//               robust estimator, E, R and t, triangulation, metric scale from the camera
//               height), updates the pose filters, stores the triangulated points, and keeps
//               this frame for the next one.
//
// Poses: odom_T_camera maps the camera's optical frame (REP-103) into the odom frame (REP-105:
// x forward, z up). The first frame defines odom: the camera sits at the origin, level, looking
// along +x. Tracking loss (too few inliers, no motion, a time jump) never moves the pose: the
// estimate is kept, the filters restart from it, and the state says what happened.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/class_set.h"
#include "ir_terrain/tracking/feature_matcher.h"
#include "ir_terrain/tracking/pose_filter.h"
#include "ir_terrain/tracking/relative_pose.h"

namespace ir_terrain::tracking {

/// The pose filters as tracking uses them: gaps in the measurements of up to 3 s (a thermal
/// camera's flat-field freeze, dropped frames) are bridged by the motion model.
inline PoseFilterParams trackingFilterDefaults() {
  PoseFilterParams p;
  p.max_dt = 3.0;
  return p;
}

struct TrackingParams {
  bool enabled = true;
  bool transfer_memberships = true;  ///< a matched feature takes over its predecessor's membership
  double transfer_blend = 1.0;       ///< share of the predecessor's membership, in [0, 1], when the
                                     ///< feature is classified as well (skip_classifier off)
  bool skip_classifier = true;       ///< tracked features are not classified again
  int lost_after_failures = 5;       ///< consecutive frames without a pose before "lost" (reset)
  double position_sigma_m = 0.02;    ///< measured relative translation: noise floor
  double position_sigma_rel = 0.2;   ///< ... plus this share of the step's length
  double rotation_sigma_deg = 0.3;   ///< measured relative rotation noise
  /// The drift of dead reckoning per frame, which the reported pose covariance accumulates
  /// (the filters take each frame's pose as a measurement with one step's noise, so theirs
  /// does not grow with the distance): position error as a share of the step's length, and
  /// rotation error about each axis. A step the filters only predicted (no pose measured, a
  /// frozen frame) drifts three times as much. Set from the NEES on the default drive and the
  /// world of seed 7, checked on seeds 11 and 13 (doc/benchmarks.md, "Covariance honesty").
  double drift_position_sigma_rel = 0.05;
  double drift_rotation_sigma_deg = 0.08;
  /// A bias of the height scale, the same for every step: the position's error along the way
  /// from odom's origin, as a share of it.
  double drift_scale_sigma = 0.03;
  /// The filters' twist covariance is set by their measurement noise (position_sigma_*,
  /// rotation_sigma_deg, pessimistic to keep their smoothing and gating robust), some 50 times
  /// the twist's true error variance: the reported one is scaled by this. Measured on the
  /// default drive and the worlds of seeds 7 and 11, checked on seed 13 (doc/benchmarks.md,
  /// "Covariance honesty").
  double twist_covariance_scale = 0.03;
  /// Search radius for the first frame after a freeze (see TerrainTracker::hold()), >= the
  /// matching radius: a 6 degree drift of the predicted heading moves features by ~70 px.
  double reacquire_radius_px = 120.0;
  MatchingParams matching;
  RelativePoseParams geometry;
  PoseFilterParams filter = trackingFilterDefaults();
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

/// Where tracking stands after a frame. kLost: too many frames without a pose, the filters
/// restart; kReset: a restart for another reason (time jump, parameters); kFrozen: a frame that
/// could not be processed, answered with the prediction.
enum class TrackingState { kOff, kInitializing, kTracking, kCoasting, kLost, kReset, kFrozen };

/// "off", "initializing", "tracking", "coasting", "lost", "reset" or "frozen": the names in
/// TerrainStatus.tracking_state and the diagnostics.
const char* toString(TrackingState state);
/// The inverse of toString; throws InvalidParameter naming the text and the accepted names.
TrackingState trackingStateFromString(const std::string& text);

/// What tracking says about one frame.
struct TrackingFrame {
  std::vector<int> match_of;   ///< per current feature: previous feature index or -1
  std::vector<long> track_id;  ///< per current feature
  std::vector<int> age;        ///< frames the track has been seen before this one
  std::vector<cv::Point2f> predicted_position;  ///< per matched feature: where it was expected
  int tracked = 0;                              ///< matched features
  int inliers = 0;                              ///< RANSAC inliers of the fundamental matrix
  bool pose_measured = false;                   ///< a relative pose was measured this frame
  TrackingState state = TrackingState::kOff;
  std::string failure;  ///< why no pose was measured ("" when measured)
  double scale = 0;     ///< metres per unit baseline this frame (NaN: no scale)
  /// The measured motion of this frame (valid when pose_measured): current_T_previous camera,
  /// translation metric when the scale was known.
  Eigen::Isometry3d measured_current_T_previous = Eigen::Isometry3d::Identity();
  /// The pose predicted for this frame's time before its measurement (from the earlier frames).
  Eigen::Isometry3d odom_T_camera_prior = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d odom_T_camera = Eigen::Isometry3d::Identity();            ///< estimate
  Eigen::Isometry3d odom_T_camera_predicted = Eigen::Isometry3d::Identity();  ///< next frame
  /// The time odom_T_camera_predicted is for (s): this frame's stamp plus the last frame
  /// interval; this frame's stamp when there is nothing to predict with.
  double predicted_stamp = 0;
  /// Of odom_T_camera, [position (odom); rotation (camera)]: the filters' own plus the drift
  /// accumulated since odom started and the scale bias's (TrackingParams::drift_*).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> twist =
      Eigen::Matrix<double, 6, 1>::Zero();  ///< v (odom), w (camera)
  /// Of twist: PoseFilter::twistCovariance() x TrackingParams::twist_covariance_scale; the
  /// identity before the filters have a state.
  Eigen::Matrix<double, 6, 6> twist_covariance = Eigen::Matrix<double, 6, 6>::Identity();
  std::vector<Eigen::Vector3d> points_odom;  ///< triangulated points of this frame, odom frame
  /// The ground's up direction (unit) in odom from this frame's plane fit (the relative pose's
  /// ground normal, turned into odom by the previous frame's pose); zero when no plane was
  /// fitted. GroundLevel gathers it.
  Eigen::Vector3d ground_up = Eigen::Vector3d::Zero();
};

class TerrainTracker {
 public:
  explicit TerrainTracker(const TrackingParams& params = {});

  /// Step 1, before classification. `stamp` in seconds.
  void match(double stamp, const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
             TrackingFrame& out);
  /// The previous frame's membership of feature j (valid after match()).
  const float* previousMembership(int j) const { return previous_.memberships.ptr<float>(j); }
  /// Step 2, after classification (and after match() on the same frame): `memberships` of the
  /// current features (CV_32F, a row per feature, a column per class of `classes`); features
  /// whose strongest class is a ground class give the height scale.
  void finish(double stamp, const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
              const cv::Mat& memberships, const common::ClassSet& classes,
              const common::CameraIntrinsics& intrinsics, TrackingFrame& out);

  /// A frame that repeats the last one (a thermal camera's flat-field correction freezes the
  /// image for 1-3 s while the rover moves on): nothing is measured, the filters and the last
  /// real frame are kept for the next real one, and `out` (the last frame's result) gets the
  /// pose predicted for `stamp` and the state "frozen". `stamp` must be after the last frame's.
  /// The next real frame is matched with reacquire_radius_px and no prior, since the motion
  /// model may have drifted by a few degrees over the freeze.
  void hold(double stamp, TrackingFrame& out);
  /// Forgets everything (e.g. the camera was restarted); the next frame starts a new odom.
  void reset();
  const TrackingParams& params() const { return params_; }
  void setParams(const TrackingParams& params);
  /// Predicted pose at a time after the last frame (odom_T_camera).
  Eigen::Isometry3d predictPose(double stamp) const;

 private:
  struct Frame {
    bool valid = false;
    double stamp = 0;
    std::vector<cv::Point2f> positions;
    std::vector<int> class_ids;
    cv::Mat descriptors, memberships;
    std::vector<long> track_id;
    std::vector<int> age;
    std::vector<bool> has_point;
    std::vector<Eigen::Vector3d> points;  // metric, in that frame's camera coordinates
  };

  // drift_covariance_ carried along the step from `from` to `to` (both odom_T_camera; first
  // order: the rotation's error moves the position by the lever), plus the step's own drift.
  Eigen::Matrix<double, 6, 6> driftAfter(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                                         bool measured) const;
  // The covariance reported with `pose`: the filters' `filter_covariance`, `drift` and the
  // scale bias's over the way from odom's origin.
  Eigen::Matrix<double, 6, 6> reportedCovariance(
      const Eigen::Matrix<double, 6, 6>& filter_covariance,
      const Eigen::Matrix<double, 6, 6>& drift, const Eigen::Isometry3d& pose) const;

  TrackingParams params_;
  FeatureMatcher matcher_;
  RelativePoseEstimator estimator_;
  PoseFilter filter_;
  Frame previous_;
  common::CameraIntrinsics intrinsics_;  // of the last frame, for the predictions of the next
  Eigen::Isometry3d odom_T_camera_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> drift_covariance_ = Eigen::Matrix<double, 6, 6>::Zero();
  int failures_ = 0;
  double frame_interval_ = 0;  // between the last two real frames, s
  bool after_freeze_ = false;  // hold() was called since the last real frame
  long next_track_id_ = 0;
  std::vector<cv::Point2f> predicted_;
};

/// The orientation the first frame gets in odom: a level camera looking along +x.
Eigen::Isometry3d initialOdomTCamera();

}  // namespace ir_terrain::tracking
