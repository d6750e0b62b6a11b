#include "ir_terrain/tracking/terrain_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/common/optical_frame.h"
#include "ir_terrain/common/parameter_checks.h"
#include "skew.h"

namespace ir_terrain::tracking {

namespace {

constexpr common::NameTable<TrackingState, 7> kTrackingStateNames = {{
    {TrackingState::kOff, "off"},
    {TrackingState::kInitializing, "initializing"},
    {TrackingState::kTracking, "tracking"},
    {TrackingState::kCoasting, "coasting"},
    {TrackingState::kLost, "lost"},
    {TrackingState::kReset, "reset"},
    {TrackingState::kFrozen, "frozen"},
}};

}  // namespace

const char* toString(TrackingState state) {
  return common::nameOf(kTrackingStateNames, state);
}

TrackingState trackingStateFromString(const std::string& text) {
  if (const auto state = common::findNamed(kTrackingStateNames, text)) return *state;
  throw common::InvalidParameter("tracking state '" + text + "': expected " +
                                 common::listOfNames(kTrackingStateNames));
}

void TrackingParams::validate() const {
  const char* owner = "TrackingParams";
  common::requireRange(owner, "transfer_blend", transfer_blend, 0, 1);
  common::requireParameter(lost_after_failures >= 1, owner, "lost_after_failures",
                           lost_after_failures, "must be >= 1");
  common::requireParameter(position_sigma_m > 0, owner, "position_sigma_m", position_sigma_m,
                           "must be > 0");
  common::requireParameter(position_sigma_rel >= 0, owner, "position_sigma_rel", position_sigma_rel,
                           "must be >= 0");
  common::requireParameter(rotation_sigma_deg > 0, owner, "rotation_sigma_deg", rotation_sigma_deg,
                           "must be > 0");
  common::requireParameter(drift_position_sigma_rel >= 0, owner, "drift_position_sigma_rel",
                           drift_position_sigma_rel, "must be >= 0");
  common::requireParameter(drift_rotation_sigma_deg >= 0, owner, "drift_rotation_sigma_deg",
                           drift_rotation_sigma_deg, "must be >= 0");
  common::requireParameter(drift_scale_sigma >= 0, owner, "drift_scale_sigma", drift_scale_sigma,
                           "must be >= 0");
  common::requirePositive(owner, "twist_covariance_scale", twist_covariance_scale);
  common::requireParameter(reacquire_radius_px > 0, owner, "reacquire_radius_px",
                           reacquire_radius_px, "must be > 0");
  matching.validate();
  geometry.validate();
  filter.validate();
}

Eigen::Isometry3d initialOdomTCamera() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = common::bodyROptical();  // a z-up odom, x forward
  return T;
}

TerrainTracker::TerrainTracker(const TrackingParams& params)
    : params_(params),
      matcher_(params.matching),
      estimator_(params.geometry),
      filter_(params.filter) {
  params_.validate();
  reset();
}

void TerrainTracker::setParams(const TrackingParams& params) {
  params.validate();
  params_ = params;
  matcher_.setParams(params.matching);
  estimator_ = RelativePoseEstimator(params.geometry);
  // The filters keep their state; new noise settings apply from the next reset.
}

void TerrainTracker::reset() {
  previous_ = Frame();
  filter_ = PoseFilter(params_.filter);
  odom_T_camera_ = initialOdomTCamera();
  drift_covariance_.setZero();
  failures_ = 0;
  frame_interval_ = 0;
}

Eigen::Matrix<double, 6, 6> TerrainTracker::driftAfter(const Eigen::Isometry3d& from,
                                                       const Eigen::Isometry3d& to,
                                                       bool measured) const {
  // [dp (odom); dtheta (camera)] with to = from * step: dp' = dp - R_from [t]x dtheta + R_from dt,
  // dtheta' = R_step^T dtheta + dtheta_step.
  const Eigen::Isometry3d step = from.inverse() * to;
  const Eigen::Vector3d t = step.translation();
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>() = -from.linear() * detail::skew(t);
  F.bottomRightCorner<3, 3>() = step.linear().transpose();
  const double grow = measured ? 1.0 : 3.0;
  const double ps = grow * params_.drift_position_sigma_rel * t.norm();
  const double rs = grow * params_.drift_rotation_sigma_deg * common::kDeg;
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  // The step's position error, isotropic in the `from` camera frame, is the same in odom.
  Q.topLeftCorner<3, 3>() = ps * ps * Eigen::Matrix3d::Identity();
  Q.bottomRightCorner<3, 3>() = rs * rs * Eigen::Matrix3d::Identity();
  return F * drift_covariance_ * F.transpose() + Q;
}

Eigen::Matrix<double, 6, 6> TerrainTracker::reportedCovariance(
    const Eigen::Matrix<double, 6, 6>& filter_covariance, const Eigen::Matrix<double, 6, 6>& drift,
    const Eigen::Isometry3d& pose) const {
  // odom's origin is the first camera position: the way is the position.
  const Eigen::Vector3d way = pose.translation();
  const double s = params_.drift_scale_sigma;
  Eigen::Matrix<double, 6, 6> cov = filter_covariance + drift;
  cov.topLeftCorner<3, 3>() += s * s * way * way.transpose();
  return cov;
}

Eigen::Isometry3d TerrainTracker::predictPose(double stamp) const {
  return filter_.initialized() && stamp >= previous_.stamp ? filter_.predict(stamp)
                                                           : odom_T_camera_;
}

void TerrainTracker::hold(double stamp, TrackingFrame& out) {
  if (!params_.enabled) return;
  after_freeze_ = previous_.valid;
  out.state = TrackingState::kFrozen;
  out.failure = "frozen frame: the image repeats the last one";
  out.pose_measured = false;
  out.inliers = 0;
  out.ground_up.setZero();  // nothing fitted: the image is the last one
  if (!filter_.initialized() || stamp < filter_.time()) return;  // nothing to predict with
  // The camera moves on while the image is frozen: report where the motion model puts it.
  out.odom_T_camera_prior = filter_.predict(stamp);
  out.odom_T_camera = out.odom_T_camera_prior;
  out.covariance =
      reportedCovariance(filter_.predictedCovariance(stamp),
                         driftAfter(odom_T_camera_, out.odom_T_camera, false), out.odom_T_camera);
  out.predicted_stamp = stamp;
  if (frame_interval_ > 0) {
    out.odom_T_camera_predicted = filter_.predict(stamp + frame_interval_);
    out.predicted_stamp = stamp + frame_interval_;
  }
}

void TerrainTracker::match(double stamp, const std::vector<cv::KeyPoint>& keypoints,
                           const cv::Mat& descriptors, TrackingFrame& out) {
  const size_t n = keypoints.size();
  out.match_of.assign(n, -1);
  out.predicted_position.clear();
  out.tracked = 0;
  out.state = params_.enabled ? TrackingState::kInitializing : TrackingState::kOff;
  out.odom_T_camera_prior = odom_T_camera_;
  if (!params_.enabled || !previous_.valid) return;
  if (stamp <= previous_.stamp || stamp - previous_.stamp > params_.filter.max_dt) {
    // Time went backwards (a bag restarted) or jumped: the old frame says nothing about this
    // one. Keep the pose, drop the frame and the filters' motion.
    previous_.valid = false;
    filter_ = PoseFilter(params_.filter);
    out.state = TrackingState::kReset;
    return;
  }
  // Where the previous features are expected now: previous camera -> predicted current camera.
  predicted_.resize(previous_.positions.size());
  const bool have_prediction = filter_.initialized();
  Eigen::Isometry3d cur_T_prev = Eigen::Isometry3d::Identity();
  if (have_prediction) {
    out.odom_T_camera_prior = filter_.predict(stamp);
    cur_T_prev = out.odom_T_camera_prior.inverse() * odom_T_camera_;
  }
  const common::CameraIntrinsics& k = intrinsics_;
  for (size_t j = 0; j < previous_.positions.size(); ++j) {
    predicted_[j] = previous_.positions[j];
    if (!have_prediction || k.fx <= 0) continue;
    Eigen::Vector3d ray;
    if (previous_.has_point[j]) {
      ray = cur_T_prev * previous_.points[j];
    } else {  // no depth: rotate the viewing ray (a point at infinity)
      ray = cur_T_prev.linear() * k.ray(previous_.positions[j].x, previous_.positions[j].y);
    }
    Eigen::Vector2d uv;
    if (k.project(ray, &uv)) predicted_[j] = cv::Point2f(uv.x(), uv.y());
  }
  // Matched where the image has the features.
  k.toImagePixels(predicted_, predicted_);
  if (after_freeze_) {
    MatchingParams wide = params_.matching;
    wide.search_radius_px = params_.reacquire_radius_px;
    matcher_.setParams(wide);
  }
  matcher_.match(predicted_, previous_.descriptors, previous_.class_ids, keypoints, descriptors,
                 out.match_of);
  if (after_freeze_) matcher_.setParams(params_.matching);
  for (size_t i = 0; i < n; ++i) {
    if (out.match_of[i] < 0) continue;
    ++out.tracked;
    out.predicted_position.push_back(predicted_[out.match_of[i]]);
  }
}

void TerrainTracker::finish(double stamp, const std::vector<cv::KeyPoint>& keypoints,
                            const cv::Mat& descriptors, const cv::Mat& memberships,
                            const common::ClassSet& classes,
                            const common::CameraIntrinsics& intrinsics, TrackingFrame& out) {
  const size_t n = keypoints.size();
  intrinsics_ = intrinsics;
  out.track_id.assign(n, -1);
  out.age.assign(n, 0);
  out.points_odom.clear();
  out.inliers = 0;
  out.pose_measured = false;
  out.failure.clear();
  out.scale = std::numeric_limits<double>::quiet_NaN();
  out.ground_up.setZero();
  out.predicted_stamp = stamp;
  if (out.match_of.size() != n) out.match_of.assign(n, -1);
  if (!params_.enabled) {
    out.state = TrackingState::kOff;
    previous_.valid = false;
    return;
  }

  Frame current;
  current.valid = true;
  current.stamp = stamp;
  current.positions.resize(n);
  current.class_ids.resize(n);
  for (size_t i = 0; i < n; ++i) current.positions[i] = keypoints[i].pt;
  // The geometry below is the pinhole's: positions are kept undistorted.
  intrinsics.toIdealPixels(current.positions, current.positions);
  for (size_t i = 0; i < n; ++i) {
    current.class_ids[i] = keypoints[i].class_id;
    const int j = out.match_of[i];
    if (j >= 0 && previous_.valid) {
      out.track_id[i] = previous_.track_id[j];
      out.age[i] = previous_.age[j] + 1;
    } else {
      out.track_id[i] = next_track_id_++;
    }
  }
  current.track_id = out.track_id;
  current.age = out.age;
  current.descriptors = descriptors.clone();
  current.memberships = memberships.clone();
  current.has_point.assign(n, false);
  current.points.assign(n, Eigen::Vector3d::Zero());

  if (previous_.valid) {
    // Matched pairs, with whether each current feature is of a ground class (height scale).
    std::vector<cv::Point2f> p1, p2;
    std::vector<std::uint8_t> on_ground;
    std::vector<int> current_index;
    for (size_t i = 0; i < n; ++i) {
      const int j = out.match_of[i];
      if (j < 0) continue;
      p1.push_back(previous_.positions[j]);
      p2.push_back(current.positions[i]);
      const float* m = memberships.ptr<float>(static_cast<int>(i));
      const int label = static_cast<int>(std::max_element(m, m + memberships.cols) - m) + 1;
      on_ground.push_back(classes.isGround(label));
      current_index.push_back(static_cast<int>(i));
    }
    RelativePose rel;
    try {
      // The filters' prediction of this step seeds the estimator (no global search needed).
      Eigen::Isometry3d prior;
      const bool have_prior = filter_.initialized() && failures_ == 0 && !after_freeze_;
      if (have_prior) prior = filter_.predict(stamp).inverse() * odom_T_camera_;
      common::CameraIntrinsics pinhole = intrinsics;
      pinhole.distortion.clear();
      rel = estimator_.estimate(p1, p2, on_ground, pinhole, have_prior ? &prior : nullptr);
    } catch (const common::Error& e) {
      rel.valid = false;
      rel.failure = e.what();
    }
    out.inliers = rel.inliers;
    out.scale = rel.scale;
    if (rel.valid) {
      // Metric step: from the ground when the height scale is there, else from the speed the
      // filter knows (a step of unknown length is still a good rotation measurement).
      double scale = rel.scale;
      double position_sigma = params_.position_sigma_m;
      if (!std::isfinite(scale)) {
        const double dt = stamp - previous_.stamp;
        scale = filter_.initialized() ? filter_.twist().head<3>().norm() * dt : 0.0;
        position_sigma = std::max(0.1, scale);
      }
      Eigen::Isometry3d cur_T_prev = Eigen::Isometry3d::Identity();
      cur_T_prev.linear() = rel.R;
      cur_T_prev.translation() = rel.t_unit * scale;
      out.measured_current_T_previous = cur_T_prev;
      // The plane's normal is in the previous camera's frame, pointing down.
      if (rel.scale_points > 0 && rel.ground_normal.squaredNorm() > 0) {
        out.ground_up = -(odom_T_camera_.linear() * rel.ground_normal).normalized();
      }
      const Eigen::Isometry3d measured = odom_T_camera_ * cur_T_prev.inverse();
      Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
      const double ps = position_sigma + params_.position_sigma_rel * scale;
      const double rs = params_.rotation_sigma_deg * common::kDeg;
      cov.diagonal() << ps * ps, ps * ps, ps * ps, rs * rs, rs * rs, rs * rs;
      const PoseFilter::Update result = filter_.update(stamp, measured, cov);
      out.pose_measured = result != PoseFilter::Update::kRejectedOutlier;
      if (!out.pose_measured) out.failure = "outlier rejected by the filter";
      // Triangulated inliers, metric, in the current camera frame.
      for (size_t k = 0; k < rel.points1.size(); ++k) {
        const int i = current_index[rel.point_match_index[k]];
        current.points[i] = cur_T_prev * (rel.points1[k] * scale);
        current.has_point[i] = scale > 0;
      }
    } else {
      out.failure = rel.failure;
      if (filter_.initialized()) filter_.predictTo(stamp);
    }
    failures_ = out.pose_measured ? 0 : failures_ + 1;
    if (failures_ >= params_.lost_after_failures) {
      // Lost: keep the pose, restart the filters and the matching from this frame.
      out.state = TrackingState::kLost;
      if (filter_.initialized()) odom_T_camera_ = filter_.estimate();
      filter_ = PoseFilter(params_.filter);
      failures_ = 0;
      current.has_point.assign(n, false);
    } else {
      out.state = out.pose_measured ? TrackingState::kTracking : TrackingState::kCoasting;
    }
  }  // else: the first frame (or the first after a reset) anchors the pose; match() set the state
  const Eigen::Isometry3d last_pose = odom_T_camera_;
  if (filter_.initialized()) odom_T_camera_ = filter_.estimate();
  if (previous_.valid) drift_covariance_ = driftAfter(last_pose, odom_T_camera_, out.pose_measured);
  out.odom_T_camera = odom_T_camera_;
  out.covariance = filter_.initialized()
                       ? reportedCovariance(filter_.covariance(), drift_covariance_, odom_T_camera_)
                       : Eigen::Matrix<double, 6, 6>::Identity();
  out.twist = filter_.initialized() ? filter_.twist() : Eigen::Matrix<double, 6, 1>::Zero();
  out.twist_covariance =
      filter_.initialized()
          ? Eigen::Matrix<double, 6, 6>(params_.twist_covariance_scale * filter_.twistCovariance())
          : Eigen::Matrix<double, 6, 6>::Identity();
  const double dt = previous_.valid ? stamp - previous_.stamp : 0.0;
  if (dt > 0) frame_interval_ = dt;
  const bool predicts = filter_.initialized() && dt > 0;
  out.odom_T_camera_predicted = predicts ? filter_.predict(stamp + dt) : odom_T_camera_;
  out.predicted_stamp = predicts ? stamp + dt : stamp;
  for (size_t i = 0; i < n; ++i) {
    if (current.has_point[i]) out.points_odom.push_back(odom_T_camera_ * current.points[i]);
  }
  if (!filter_.initialized()) {
    // Anchor the filters at the current pose, so the next measurement chains onto it.
    filter_.update(stamp, odom_T_camera_, Eigen::Matrix<double, 6, 6>::Identity() * 1e-6);
  }
  previous_ = std::move(current);
  after_freeze_ = false;
}

}  // namespace ir_terrain::tracking
