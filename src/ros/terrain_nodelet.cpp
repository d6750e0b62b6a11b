#include "ir_terrain/ros/terrain_nodelet.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_eigen/tf2_eigen.h>

#include <pluginlib/class_list_macros.hpp>
#include "ir_terrain/TerrainFeatures.h"
#include "ir_terrain/TerrainStatus.h"

#include "ir_terrain/common/errors.h"
#include "ir_terrain/evaluation/segmentation_evaluation.h"
#include "ir_terrain/ros/image_conversion.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

TerrainPipelineParams TerrainNodelet::readParams(ros::NodeHandle& pnh) const {
  TerrainPipelineParams p;
  pnh.param("radius_px", p.segmentation.radius_px, p.segmentation.radius_px);
  pnh.param("sigma_px", p.segmentation.sigma_px, p.segmentation.sigma_px);
  pnh.param("threshold", p.segmentation.threshold, p.segmentation.threshold);
  pnh.param("grid_factor", p.segmentation.grid_factor, p.segmentation.grid_factor);
  pnh.param("gain_mode", p.gain.mode, p.gain.mode);
  pnh.param("gain_low_percentile", p.gain.low_percentile, p.gain.low_percentile);
  pnh.param("gain_high_percentile", p.gain.high_percentile, p.gain.high_percentile);
  pnh.param("gain_adaptation", p.gain.adaptation, p.gain.adaptation);
  pnh.param("gain_freeze_after_frames", p.gain.freeze_after_frames, p.gain.freeze_after_frames);
  pnh.param("gain_manual_low", p.gain.manual_low, p.gain.manual_low);
  pnh.param("gain_manual_high", p.gain.manual_high, p.gain.manual_high);
  auto& t = p.tracking;
  pnh.param("use_tracking", t.enabled, t.enabled);
  pnh.param("transfer_memberships", t.transfer_memberships, t.transfer_memberships);
  pnh.param("transfer_blend", t.transfer_blend, t.transfer_blend);
  pnh.param("skip_classifier", t.skip_classifier, t.skip_classifier);
  pnh.param("search_radius_px", t.matching.search_radius_px, t.matching.search_radius_px);
  pnh.param("max_descriptor_distance", t.matching.max_descriptor_distance,
            t.matching.max_descriptor_distance);
  pnh.param("estimator", t.geometry.estimator, t.geometry.estimator);
  pnh.param("ransac_threshold_px", t.geometry.ransac_threshold_px, t.geometry.ransac_threshold_px);
  pnh.param("camera_height_m", t.geometry.camera_height_m, t.geometry.camera_height_m);
  return p;
}

void TerrainNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  std::string model_path;
  pnh.param<std::string>("model", model_path, "");
  pnh.param("overlay_alpha", overlay_alpha_, overlay_alpha_);
  int queue_size = 5;
  pnh.param("queue_size", queue_size, queue_size);
  try {
    auto model = std::make_shared<learning::TerrainModel>(learning::loadModel(model_path));
    pipeline_ = std::make_unique<TerrainPipeline>(model, readParams(pnh));
    NODELET_INFO("ir_terrain: model '%s' (%s) loaded from %s", model->name.c_str(),
                 model->type().c_str(), model_path.c_str());
  } catch (const Error& e) {
    // Configuration error: say so once, loudly, and stay up without subscribing.
    NODELET_ERROR("ir_terrain: cannot start the terrain pipeline: %s (parameter ~model = '%s')",
                  e.what(), model_path.c_str());
    return;
  }
  pnh.param("odom_frame", odom_frame_, odom_frame_);
  pnh.param<std::string>("camera_frame", camera_frame_, "");
  pnh.param("publish_tf", publish_tf_, publish_tf_);
  std::string tf_pose = "predicted";
  pnh.param("tf_pose", tf_pose, tf_pose);
  tf_predicted_ = tf_pose != "estimated";
  use_tracking_ = pipeline_->params().tracking.enabled;  // dynamic_reconfigure may change it
  pnh.param("always_subscribe", always_subscribe_, always_subscribe_);
  pnh.param("expected_rate", expected_rate_, expected_rate_);
  min_rate_ = 0.7 * expected_rate_;
  max_rate_ = 1.3 * expected_rate_;
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("ir_terrain");
  input_rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.0, 10));
  input_stamps_ = std::make_unique<diagnostic_updater::TimeStampStatus>(
      diagnostic_updater::TimeStampStatusParam(-1.0, 1.0));
  updater_->add(*input_rate_);
  updater_->add(*input_stamps_);
  updater_->add("pipeline", this, &TerrainNodelet::diagnosePipeline);
  // Also without frames, so that "no input" shows up.
  diagnostics_timer_ =
      nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
        std::lock_guard<std::mutex> lock(mutex_);
        updater_->update();
      });
  queue_size_ = queue_size;
  // Lazy subscription, as image_proc does: the camera is subscribed only while an output has a
  // subscriber. tf has no subscriber count, so publishing the pose on tf keeps it subscribed.
  std::lock_guard<std::mutex> lock(connect_mutex_);
  const ros::SubscriberStatusCallback connect = [this](const ros::SingleSubscriberPublisher&) {
    updateSubscription();
  };
  const image_transport::SubscriberStatusCallback image_connect =
      [this](const image_transport::SingleSubscriberPublisher&) { updateSubscription(); };
  // Pose outputs exist even with tracking off: dynamic_reconfigure may turn it on.
  tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  odometry_pub_ = nh.advertise<nav_msgs::Odometry>("odometry", 10, connect, connect);
  predicted_pub_ = nh.advertise<geometry_msgs::PoseStamped>("pose_predicted", 10, connect, connect);
  points_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points", 5, connect, connect);
  features_pub_ = nh.advertise<ir_terrain::TerrainFeatures>("features", 5, connect, connect);
  status_pub_ = nh.advertise<ir_terrain::TerrainStatus>("status", 10, connect, connect);
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  labels_pub_ = it_->advertise("labels", 1, image_connect, image_connect);
  color_pub_ = it_->advertise("labels_color", 1, image_connect, image_connect);
  confidence_pub_ = it_->advertise("confidence", 1, image_connect, image_connect);
  // The features' settings start as the model's, unless the parameters say otherwise.
  const USurfParams& features = pipeline_->model().features;
  if (!pnh.hasParam("hessian_threshold")) {
    pnh.setParam("hessian_threshold", static_cast<double>(features.detector.hessian_threshold));
  }
  if (!pnh.hasParam("cell_size_px")) pnh.setParam("cell_size_px", features.selection.cell_size_px);
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<ir_terrain::TerrainConfig>>(
      reconfigure_mutex_, pnh);
  reconfigure_->setCallback(
      [this](ir_terrain::TerrainConfig& config, uint32_t level) { onReconfigure(config, level); });
  ready_ = true;
  updateSubscriptionLocked();
}

void TerrainNodelet::onReconfigure(ir_terrain::TerrainConfig& config, uint32_t /*level*/) {
  std::lock_guard<std::mutex> lock(mutex_);
  TerrainPipelineParams p = pipeline_->params();
  p.segmentation.radius_px = config.radius_px;
  p.segmentation.sigma_px = config.sigma_px;
  p.segmentation.threshold = config.threshold;
  p.segmentation.grid_factor = config.grid_factor;
  p.tracking.enabled = config.use_tracking;
  p.tracking.transfer_memberships = config.transfer_memberships;
  p.tracking.skip_classifier = config.skip_classifier;
  p.tracking.matching.search_radius_px = config.search_radius_px;
  p.tracking.matching.max_descriptor_distance = config.max_descriptor_distance;
  p.gain.mode = config.gain_mode;
  p.gain.low_percentile = config.gain_low_percentile;
  p.gain.high_percentile = config.gain_high_percentile;
  p.gain.adaptation = config.gain_adaptation;
  p.gain.manual_low = config.gain_manual_low;
  p.gain.manual_high = config.gain_manual_high;
  USurfParams features = pipeline_->model().features;
  features.detector.hessian_threshold = static_cast<float>(config.hessian_threshold);
  features.selection.cell_size_px = config.cell_size_px;
  try {
    pipeline_->setParams(p);
    pipeline_->setFeatureParams(features);
    use_tracking_ = p.tracking.enabled;
    NODELET_INFO(
        "ir_terrain: reconfigured (threshold %.2g, cell %d px, r %.0f px, t %.2f, "
        "tracking %s)",
        config.hessian_threshold, config.cell_size_px, config.radius_px, config.threshold,
        use_tracking_ ? "on" : "off");
  } catch (const Error& e) {
    NODELET_ERROR("ir_terrain: reconfiguration refused, keeping the previous settings: %s",
                  e.what());
  }
}

void TerrainNodelet::updateSubscription() {
  std::lock_guard<std::mutex> lock(connect_mutex_);
  updateSubscriptionLocked();
}

void TerrainNodelet::updateSubscriptionLocked() {
  if (!ready_) return;  // callbacks that fire while onInit() is still advertising
  const bool wanted =
      always_subscribe_ || (use_tracking_ && publish_tf_) || labels_pub_.getNumSubscribers() > 0 ||
      color_pub_.getNumSubscribers() > 0 || confidence_pub_.getNumSubscribers() > 0 ||
      features_pub_.getNumSubscribers() > 0 || status_pub_.getNumSubscribers() > 0 ||
      odometry_pub_.getNumSubscribers() > 0 || predicted_pub_.getNumSubscribers() > 0 ||
      points_pub_.getNumSubscribers() > 0;
  if (wanted && !camera_sub_) {
    camera_sub_ = it_->subscribeCamera("image", queue_size_, &TerrainNodelet::onImage, this);
    NODELET_DEBUG("ir_terrain: subscribed to %s", camera_sub_.getTopic().c_str());
  } else if (!wanted && camera_sub_) {
    camera_sub_.shutdown();
    NODELET_DEBUG("ir_terrain: nobody listens, unsubscribed from the camera");
  }
}

namespace {

CameraIntrinsics intrinsicsOf(const sensor_msgs::CameraInfo& info) {
  CameraIntrinsics k;
  k.width = static_cast<int>(info.width);
  k.height = static_cast<int>(info.height);
  k.fx = info.K[0];
  k.cx = info.K[2];
  k.fy = info.K[4];
  k.cy = info.K[5];
  try {
    k.validate();
  } catch (const InvalidParameter& e) {
    throw InvalidInput(std::string("camera_info: ") + e.what());
  }
  return k;
}

}  // namespace

void TerrainNodelet::diagnosePipeline(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const double budget_ms = 1000.0 / expected_rate_;
  const tracking::TrackingFrame& t = result_.tracking;
  status.summary(diagnostic_msgs::DiagnosticStatus::OK, "terrain pipeline running");
  if (frames_ == 0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no frame processed yet");
  } else if (last_total_ms_ > budget_ms) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   "processing slower than the expected frame rate");
  } else if (last_total_ms_ > 0.75 * budget_ms) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "processing close to the frame budget");
  } else if (result_.keypoints.size() < 50) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "few features (featureless view?)");
  } else if (use_tracking_ && (t.state == "lost" || t.state == "reset")) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "tracking " + t.state + ": " + t.failure);
  }
  status.add("frames processed", frames_);
  status.add("frames skipped (bad input)", skipped_);
  status.add("frames missing (stamp gaps)", gaps_);
  status.add("processing time last (ms)", last_total_ms_);
  status.add("processing time worst (ms)", worst_total_ms_);
  status.add("frame budget (ms)", budget_ms);
  status.add("features", result_.keypoints.size());
  status.add("classified", result_.classified);
  status.add("tracked", t.tracked);
  status.add("inliers", t.inliers);
  status.add("tracking state", t.state);
}

void TerrainNodelet::onImage(const sensor_msgs::ImageConstPtr& image,
                             const sensor_msgs::CameraInfoConstPtr& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  input_rate_->tick();
  input_stamps_->tick(image->header.stamp);
  const ros::Time previous_stamp = last_stamp_;
  last_stamp_ = image->header.stamp;
  if (!previous_stamp.isZero() && image->header.stamp > previous_stamp &&
      (image->header.stamp - previous_stamp).toSec() > 1.5 / expected_rate_) {
    gaps_ += std::lround((image->header.stamp - previous_stamp).toSec() * expected_rate_) - 1;
  }
  try {
    const cv::Mat frame = imageView(*image);
    if (use_tracking_) {
      if (!previous_stamp.isZero() && image->header.stamp < previous_stamp) {
        NODELET_WARN("ir_terrain: time went backwards (%.3f -> %.3f s): tracking restarts",
                     previous_stamp.toSec(), image->header.stamp.toSec());
        pipeline_->resetTracking();
      }
      pipeline_->process(frame, image->header.stamp.toSec(), intrinsicsOf(*info), result_);
    } else {
      pipeline_->process(frame, result_);
    }
  } catch (const Error& e) {
    NODELET_ERROR_THROTTLE(5.0, "ir_terrain: frame %u at %.3f skipped: %s", image->header.seq,
                           image->header.stamp.toSec(), e.what());
    ++skipped_;
    updater_->update();
    return;
  } catch (const cv::Exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "ir_terrain: frame %u at %.3f skipped: OpenCV: %s",
                           image->header.seq, image->header.stamp.toSec(), e.what());
    ++skipped_;
    updater_->update();
    return;
  }
  ++frames_;
  last_total_ms_ = result_.times.total();
  worst_total_ms_ = std::max(worst_total_ms_, last_total_ms_);
  updater_->update();
  if (labels_pub_.getNumSubscribers() > 0) {
    labels_pub_.publish(
        cv_bridge::CvImage(image->header, enc::MONO8, result_.segmentation.labels).toImageMsg());
  }
  if (color_pub_.getNumSubscribers() > 0) {
    color_pub_.publish(cv_bridge::CvImage(image->header, enc::BGR8,
                                          overlayLabels(result_.image8, result_.segmentation.labels,
                                                        overlay_alpha_))
                           .toImageMsg());
  }
  if (confidence_pub_.getNumSubscribers() > 0) {
    cv::Mat confidence8;
    result_.segmentation.confidence.convertTo(confidence8, CV_8U, 255.0);
    confidence_pub_.publish(
        cv_bridge::CvImage(image->header, enc::MONO8, confidence8).toImageMsg());
  }
  if (use_tracking_) publishPose(image->header);
  publishFeatures(image->header);
}

void TerrainNodelet::publishFeatures(const std_msgs::Header& header) {
  const tracking::TrackingFrame& t = result_.tracking;
  if (features_pub_.getNumSubscribers() > 0) {
    ir_terrain::TerrainFeatures msg;
    msg.header = header;
    msg.class_names.assign(terrainClassNames().begin(), terrainClassNames().end());
    msg.features.resize(result_.keypoints.size());
    for (size_t i = 0; i < result_.keypoints.size(); ++i) {
      const cv::KeyPoint& k = result_.keypoints[i];
      ir_terrain::TerrainFeature& f = msg.features[i];
      f.x = k.pt.x;
      f.y = k.pt.y;
      f.scale = 1.2f * k.size / 9.0f;
      f.response = k.response;
      f.laplacian_sign = static_cast<std::int8_t>(k.class_id);
      const float* m = result_.memberships.ptr<float>(static_cast<int>(i));
      f.membership.assign(m, m + kNumClasses);
      f.track_id = i < t.track_id.size() ? t.track_id[i] : -1;
      f.age = i < t.age.size() ? t.age[i] : 0;
    }
    features_pub_.publish(msg);
  }
  if (status_pub_.getNumSubscribers() > 0) {
    ir_terrain::TerrainStatus status;
    status.header = header;
    status.features = static_cast<std::uint32_t>(result_.keypoints.size());
    status.tracked = static_cast<std::uint32_t>(t.tracked);
    status.classified = static_cast<std::uint32_t>(result_.classified);
    status.inliers = static_cast<std::uint32_t>(t.inliers);
    status.tracking_state = t.state;
    status.failure = t.failure;
    const StageTimes& times = result_.times;
    status.gain_ms = times.gain_ms;
    status.features_ms = times.features_ms;
    status.match_ms = times.match_ms;
    status.classify_ms = times.classify_ms;
    status.segment_ms = times.segment_ms;
    status.pose_ms = times.pose_ms;
    status.total_ms = times.total();
    status_pub_.publish(status);
  }
}

void TerrainNodelet::publishPose(const std_msgs::Header& header) {
  const tracking::TrackingFrame& t = result_.tracking;
  const std::string child = camera_frame_.empty() ? header.frame_id : camera_frame_;
  if (publish_tf_) {
    geometry_msgs::TransformStamped tf =
        tf2::eigenToTransform(tf_predicted_ ? t.odom_T_camera_prior : t.odom_T_camera);
    tf.header.stamp = header.stamp;
    tf.header.frame_id = odom_frame_;
    tf.child_frame_id = child;
    tf_broadcaster_->sendTransform(tf);
  }
  if (odometry_pub_.getNumSubscribers() > 0) {
    nav_msgs::Odometry odom;
    odom.header.stamp = header.stamp;
    odom.header.frame_id = odom_frame_;
    odom.child_frame_id = child;
    odom.pose.pose = tf2::toMsg(t.odom_T_camera);
    // Filter covariance: [position (odom); rotation vector], the order ROS uses (x y z, rx ry rz).
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) odom.pose.covariance[6 * r + c] = t.covariance(r, c);
    }
    // Twist in the child frame: the linear velocity rotated from odom into the camera frame.
    const Eigen::Vector3d v = t.odom_T_camera.linear().transpose() * t.twist.head<3>();
    odom.twist.twist.linear.x = v.x();
    odom.twist.twist.linear.y = v.y();
    odom.twist.twist.linear.z = v.z();
    odom.twist.twist.angular.x = t.twist(3);
    odom.twist.twist.angular.y = t.twist(4);
    odom.twist.twist.angular.z = t.twist(5);
    odometry_pub_.publish(odom);
  }
  if (points_pub_.getNumSubscribers() > 0) {
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = header.stamp;
    cloud.header.frame_id = odom_frame_;
    sensor_msgs::PointCloud2Modifier modifier(cloud);
    modifier.setPointCloud2FieldsByString(1, "xyz");
    modifier.resize(t.points_odom.size());
    // The iterators take the address of the first point: undefined on a cloud without points.
    if (!t.points_odom.empty()) {
      sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
      for (const Eigen::Vector3d& p : t.points_odom) {
        *x = static_cast<float>(p.x());
        *y = static_cast<float>(p.y());
        *z = static_cast<float>(p.z());
        ++x, ++y, ++z;
      }
    }
    points_pub_.publish(cloud);
  }
  if (predicted_pub_.getNumSubscribers() > 0) {
    geometry_msgs::PoseStamped predicted;
    predicted.header.stamp = header.stamp;
    predicted.header.frame_id = odom_frame_;
    predicted.pose = tf2::toMsg(t.odom_T_camera_predicted);
    predicted_pub_.publish(predicted);
  }
}

}  // namespace ir_terrain::ros_io

PLUGINLIB_EXPORT_CLASS(ir_terrain::ros_io::TerrainNodelet, nodelet::Nodelet)
