#include "ir_terrain/ros/terrain_nodelet.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/master.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

#include <pluginlib/class_list_macros.hpp>
#include "ir_terrain/TerrainFeatures.h"
#include "ir_terrain/TerrainStatus.h"

#include <algorithm>
#include <limits>
#include <optional>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/ros/camera_info_conversion.h"
#include "ir_terrain/ros/image_conversion.h"
#include "ir_terrain/ros/terrain_messages.h"
#include "ir_terrain/visualization/label_overlay.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

pipeline::TerrainPipelineParams TerrainNodelet::readParams(ros::NodeHandle& pnh) const {
  pipeline::TerrainPipelineParams p;
  pnh.param("radius_px", p.segmentation.radius_px, p.segmentation.radius_px);
  pnh.param("sigma_px", p.segmentation.sigma_px, p.segmentation.sigma_px);
  pnh.param("threshold", p.segmentation.threshold, p.segmentation.threshold);
  pnh.param("grid_factor", p.segmentation.grid_factor, p.segmentation.grid_factor);
  std::string gain_mode = toString(p.gain.mode);
  pnh.param("gain_mode", gain_mode, gain_mode);
  p.gain.mode = pipeline::gainModeFromString(gain_mode);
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
  std::string estimator = toString(t.geometry.estimator);
  pnh.param("estimator", estimator, estimator);
  t.geometry.estimator = tracking::robustEstimatorFromString(estimator);
  pnh.param("ransac_threshold_px", t.geometry.ransac_threshold_px, t.geometry.ransac_threshold_px);
  pnh.param("camera_height_m", t.geometry.camera_height_m, t.geometry.camera_height_m);
  pnh.param("reacquire_radius_px", t.reacquire_radius_px, t.reacquire_radius_px);
  pnh.param("hold_frozen_frames", p.hold_frozen_frames, p.hold_frozen_frames);
  pnh.param("max_frozen_s", p.max_frozen_s, p.max_frozen_s);
  return p;
}

namespace {

// ~tf_pose: which pose goes out on tf for the image time.
enum class TfPose { kPredicted, kEstimated };
constexpr common::NameTable<TfPose, 2> kTfPoseNames = {{
    {TfPose::kPredicted, "predicted"},
    {TfPose::kEstimated, "estimated"},
}};

// Frames whose stamps give the measured rate: about a second of a 30 Hz camera.
constexpr size_t kRateIntervals = 31;

}  // namespace

void TerrainNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param("overlay_alpha", overlay_alpha_, overlay_alpha_);
  pnh.param("queue_size", queue_size_, queue_size_);
  pnh.param("crop_top", crop_top_, crop_top_);
  pnh.param("crop_bottom", crop_bottom_, crop_bottom_);
  pnh.param("rectified", rectified_, rectified_);
  pnh.param("max_stamp_regression", max_stamp_regression_, max_stamp_regression_);
  pnh.param("odom_frame", odom_frame_, odom_frame_);
  pnh.param<std::string>("camera_frame", camera_frame_, "");
  pnh.param<std::string>("base_frame", base_frame_, "base_link");
  pnh.param("publish_tf", publish_tf_, publish_tf_);
  pnh.param("always_subscribe", always_subscribe_, always_subscribe_);
  expected_rate_set_ = pnh.getParam("expected_rate", expected_rate_);
  if (expected_rate_set_ && !(expected_rate_ > 0)) {
    NODELET_ERROR("ir_terrain: ~expected_rate = %g is not a rate; measuring it from the stamps",
                  expected_rate_);
    expected_rate_set_ = false;
    expected_rate_ = 0;
  }
  if (expected_rate_set_) {
    setExpectedRate(expected_rate_);
  } else {
    max_rate_ = std::numeric_limits<double>::infinity();  // no bound before it is measured
  }

  // The diagnostics first: whatever stops the nodelet below shows there.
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
        // The updater paces itself by ros::Time: after /clock went back (a looping bag) it
        // would stay silent until the clock is past its old schedule.
        const ros::Time now = ros::Time::now();
        // The input rate's window holds the times of its last updates: from before simulated
        // time started (zero) or before the clock went back, they would read as a rate of
        // nearly zero for the next ten updates. It starts again on the clock as it is now.
        if (last_diagnostics_clock_.isZero() || now < last_diagnostics_clock_) {
          input_rate_->clear();
        }
        if (now < last_diagnostics_clock_) {
          updater_->force_update();
        } else {
          updater_->update();
        }
        last_diagnostics_clock_ = now;
        checkInputTopics();
      });

  // Start-up parameters the nodelet cannot work without.
  std::string transport = "raw";
  pnh.param("image_transport", transport, transport);
  std::string tf_pose = "predicted";
  pnh.param("tf_pose", tf_pose, tf_pose);
  const std::optional<TfPose> tf_pose_value = common::findNamed(kTfPoseNames, tf_pose);
  if (transport != "raw" && transport != "compressed") {
    config_error_ = "~image_transport = '" + transport +
                    "': this nodelet takes 'raw' (sensor_msgs/Image) or 'compressed' "
                    "(sensor_msgs/CompressedImage, decoded with OpenCV)";
  } else if (!tf_pose_value) {
    config_error_ = "~tf_pose = '" + tf_pose + "': it is " + common::listOfNames(kTfPoseNames, "'");
  } else if (crop_top_ < 0 || crop_bottom_ < 0) {
    config_error_ = "~crop_top = " + std::to_string(crop_top_) +
                    ", ~crop_bottom = " + std::to_string(crop_bottom_) +
                    ": rows to leave out, never negative";
  } else if (queue_size_ < 1) {
    config_error_ = "~queue_size = " + std::to_string(queue_size_) + ": at least 1";
  }
  if (!config_error_.empty()) {
    NODELET_ERROR("ir_terrain: %s; not subscribing", config_error_.c_str());
    return;
  }
  compressed_input_ = transport == "compressed";
  tf_predicted_ = *tf_pose_value == TfPose::kPredicted;

  // The model: without one the nodelet stays up and says why, until one is loaded.
  hessian_from_model_ = !pnh.hasParam("hessian_threshold");
  cell_size_from_model_ = !pnh.hasParam("cell_size_px");
  pnh.param<std::string>("model", model_path_, "");
  try {
    auto model = std::make_shared<learning::TerrainModel>(learning::loadModel(model_path_));
    startPipeline(model);
    NODELET_INFO("ir_terrain: model '%s' (%s) loaded from %s", model->name.c_str(),
                 model->type().c_str(), model_path_.c_str());
  } catch (const common::Error& e) {
    model_error_ = "no model: cannot start the terrain pipeline with ~model = '" + model_path_ +
                   "': " + e.what() + "; load one with ~reload_model or reconfigure `model`";
    NODELET_ERROR("ir_terrain: %s", model_error_.c_str());
  }
  // The tracking switch as the parameters set it; dynamic_reconfigure may change it.
  pnh.param("use_tracking", use_tracking_, use_tracking_);

  if (compressed_input_) {
    compressed_sync_ = std::make_unique<
        message_filters::TimeSynchronizer<sensor_msgs::CompressedImage, sensor_msgs::CameraInfo>>(
        compressed_sub_, info_sub_, queue_size_);
    compressed_sync_->registerCallback(boost::bind(&TerrainNodelet::onCompressedImage, this,
                                                   boost::placeholders::_1,
                                                   boost::placeholders::_2));
  }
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
  // The mounting and the camera frame's parents come from tf (a listener with its own thread).
  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh, true);
  odometry_pub_ = nh.advertise<nav_msgs::Odometry>("odometry", 10, connect, connect);
  predicted_pub_ = nh.advertise<geometry_msgs::PoseStamped>("pose_predicted", 10, connect, connect);
  points_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points", 5, connect, connect);
  features_pub_ = nh.advertise<ir_terrain::TerrainFeatures>("features", 5, connect, connect);
  status_pub_ = nh.advertise<ir_terrain::TerrainStatus>("status", 10, connect, connect);
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  labels_pub_ = it_->advertise("labels", 1, image_connect, image_connect);
  color_pub_ = it_->advertise("labels_color", 1, image_connect, image_connect);
  confidence_pub_ = it_->advertise("confidence", 1, image_connect, image_connect);
  // One camera_info for the three images (one pixel grid), where image_transport's camera
  // subscribers look for it: beside them. Not when that is the camera's own (the nodelet run in
  // the camera's namespace), which then describes the labels too.
  const std::string input_info = image_transport::getCameraInfoTopic(nh.resolveName("image"));
  if (nh.resolveName("camera_info") != input_info) {
    camera_info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("camera_info", 5, connect, connect);
  } else {
    NODELET_WARN(
        "ir_terrain: the outputs are in the camera's namespace: the labels' camera_info "
        "is the camera's own %s (not published again; wrong by the rows cropped, if "
        "any); run the nodelet in a namespace of its own (ir_terrain.launch: "
        "<camera>/terrain)",
        input_info.c_str());
  }
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<ir_terrain::TerrainConfig>>(
      reconfigure_mutex_, pnh);
  reconfigure_->setCallback(
      [this](ir_terrain::TerrainConfig& config, uint32_t level) { onReconfigure(config, level); });
  reload_service_ = pnh.advertiseService("reload_model", &TerrainNodelet::onReloadModel, this);
  ready_ = true;
  updateSubscriptionLocked();
}

bool TerrainNodelet::hasPipeline() {
  std::lock_guard<std::mutex> lock(mutex_);
  return pipeline_ != nullptr;
}

void TerrainNodelet::startPipeline(const std::shared_ptr<learning::TerrainModel>& model) {
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  auto pipeline = std::make_unique<pipeline::TerrainPipeline>(model, readParams(pnh));
  // The features' settings: the model's, unless set at start-up. The parameters then say what
  // is used, and the reconfigure server starts from them (and shows them).
  features::USurfParams features = model->features;
  if (hessian_from_model_) {
    pnh.setParam("hessian_threshold", static_cast<double>(features.detector.hessian_threshold));
  } else {
    double hessian_threshold = features.detector.hessian_threshold;
    pnh.param("hessian_threshold", hessian_threshold, hessian_threshold);
    features.detector.hessian_threshold = static_cast<float>(hessian_threshold);
  }
  if (cell_size_from_model_) {
    pnh.setParam("cell_size_px", features.selection.cell_size_px);
  } else {
    pnh.param("cell_size_px", features.selection.cell_size_px, features.selection.cell_size_px);
  }
  pipeline->setFeatureParams(features);
  std::lock_guard<std::mutex> lock(mutex_);
  pipeline_ = std::move(pipeline);
  model_error_.clear();
}

bool TerrainNodelet::reloadModel(const std::string& path, std::string* message) {
  try {
    auto model = std::make_shared<learning::TerrainModel>(learning::loadModel(path));
    bool started = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (pipeline_) pipeline_->setModel(model);
      started = pipeline_ != nullptr;
    }
    if (!started) startPipeline(model);
    std::lock_guard<std::mutex> lock(mutex_);
    model_path_ = path;
    *message = "model '" + model->name + "' (" + model->type() + ") loaded from " + path;
    NODELET_INFO("ir_terrain: %s", message->c_str());
    return true;
  } catch (const common::Error& e) {
    *message = std::string("model not changed (") +
               (hasPipeline() ? "still " + model_path_ : std::string("none loaded")) +
               "): " + e.what();
    NODELET_ERROR("ir_terrain: %s", message->c_str());
    return false;
  }
}

bool TerrainNodelet::onReloadModel(std_srvs::Trigger::Request& /*request*/,
                                   std_srvs::Trigger::Response& response) {
  // Reads ~model again: the way to load a model file that was replaced in place.
  std::string path = model_path_;
  getPrivateNodeHandle().getParam("model", path);
  const bool first = !hasPipeline();
  response.success = reloadModel(path, &response.message);
  if (first && response.success && reconfigure_) {
    // The first model sets the features' settings the reconfigure server shows.
    boost::recursive_mutex::scoped_lock lock(reconfigure_mutex_);
    ir_terrain::TerrainConfig config = config_;
    config.model = model_path_;
    readFeatureSettings(config);
    reconfigure_->updateConfig(config);
    config_ = config;
  }
  return true;
}

void TerrainNodelet::onReconfigure(ir_terrain::TerrainConfig& config, uint32_t /*level*/) {
  const bool first = !hasPipeline();
  // Without a pipeline, the same path again is another try (the file may have been fixed);
  // not during onInit, which has just tried it.
  if (!config.model.empty() && (config.model != model_path_ || (first && ready_))) {
    std::string message;
    // The first model sets the features' settings (unless they were set).
    if (reloadModel(config.model, &message) && first) readFeatureSettings(config);
  }
  config.model = model_path_;  // the model in use: a refused path reverts
  config_ = config;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pipeline_) applyConfig(config);
  }
  // Tracking switched on keeps the camera subscribed for tf; switched off it may not.
  if (ready_) updateSubscription();
}

void TerrainNodelet::readFeatureSettings(ir_terrain::TerrainConfig& config) {
  // startPipeline() leaves them on the parameter server.
  getPrivateNodeHandle().getParam("hessian_threshold", config.hessian_threshold);
  getPrivateNodeHandle().getParam("cell_size_px", config.cell_size_px);
}

void TerrainNodelet::applyConfig(const ir_terrain::TerrainConfig& config) {
  pipeline::TerrainPipelineParams p = pipeline_->params();
  p.segmentation.radius_px = config.radius_px;
  p.segmentation.sigma_px = config.sigma_px;
  p.segmentation.threshold = config.threshold;
  p.segmentation.grid_factor = config.grid_factor;
  p.tracking.enabled = config.use_tracking;
  p.tracking.transfer_memberships = config.transfer_memberships;
  p.tracking.skip_classifier = config.skip_classifier;
  p.tracking.matching.search_radius_px = config.search_radius_px;
  p.tracking.matching.max_descriptor_distance = config.max_descriptor_distance;
  p.gain.low_percentile = config.gain_low_percentile;
  p.gain.high_percentile = config.gain_high_percentile;
  p.gain.adaptation = config.gain_adaptation;
  p.gain.manual_low = config.gain_manual_low;
  p.gain.manual_high = config.gain_manual_high;
  features::USurfParams features = pipeline_->model().features;
  features.detector.hessian_threshold = static_cast<float>(config.hessian_threshold);
  features.selection.cell_size_px = config.cell_size_px;
  try {
    // In the try: a mode name that is not one refuses the reconfiguration like a bad value.
    p.gain.mode = pipeline::gainModeFromString(config.gain_mode);
    pipeline_->setParams(p);
    pipeline_->setFeatureParams(features);
    use_tracking_ = p.tracking.enabled;
    NODELET_INFO(
        "ir_terrain: reconfigured (threshold %.2g, cell %d px, r %.0f px, t %.2f, "
        "tracking %s)",
        config.hessian_threshold, config.cell_size_px, config.radius_px, config.threshold,
        use_tracking_ ? "on" : "off");
  } catch (const common::Error& e) {
    NODELET_ERROR("ir_terrain: reconfiguration refused, keeping the previous settings: %s",
                  e.what());
  }
}

bool TerrainNodelet::anyoneListens() const {
  for (const ros::Publisher* p : {&camera_info_pub_, &features_pub_, &status_pub_, &odometry_pub_,
                                  &predicted_pub_, &points_pub_}) {
    if (p->getNumSubscribers() > 0) return true;
  }
  for (const image_transport::Publisher* p : {&labels_pub_, &color_pub_, &confidence_pub_}) {
    if (p->getNumSubscribers() > 0) return true;
  }
  return false;
}

void TerrainNodelet::updateSubscription() {
  std::lock_guard<std::mutex> lock(connect_mutex_);
  updateSubscriptionLocked();
}

void TerrainNodelet::updateSubscriptionLocked() {
  if (!ready_) return;  // callbacks that fire while onInit() is still advertising
  const bool wanted = always_subscribe_ || (use_tracking_ && publish_tf_) || anyoneListens();
  if (wanted && !subscribed_) {
    ros::NodeHandle& nh = getNodeHandle();
    if (compressed_input_) {
      // As image_transport names them: <image>/compressed, camera_info beside the image.
      const std::string image_topic = nh.resolveName("image");
      compressed_sub_.subscribe(nh, image_topic + "/compressed", queue_size_);
      info_sub_.subscribe(nh, image_transport::getCameraInfoTopic(image_topic), queue_size_);
      NODELET_DEBUG("ir_terrain: subscribed to %s", compressed_sub_.getTopic().c_str());
    } else {
      // Raw, whatever the manager's ~image_transport says: this nodelet reads its own.
      camera_sub_ = it_->subscribeCamera("image", queue_size_, &TerrainNodelet::onImage, this,
                                         image_transport::TransportHints("raw"));
      NODELET_DEBUG("ir_terrain: subscribed to %s", camera_sub_.getTopic().c_str());
    }
    subscribed_ = true;
    last_frame_wall_ = ros::WallTime::now();
  } else if (!wanted && subscribed_) {
    camera_sub_.shutdown();
    compressed_sub_.unsubscribe();
    info_sub_.unsubscribe();
    subscribed_ = false;
    NODELET_DEBUG("ir_terrain: nobody listens, unsubscribed from the camera");
  }
}

void TerrainNodelet::diagnosePipeline(diagnostic_updater::DiagnosticStatusWrapper& status) {
  // No budget before the rate is known.
  const double budget_ms =
      expected_rate_ > 0 ? 1000.0 / expected_rate_ : std::numeric_limits<double>::infinity();
  const tracking::TrackingFrame& t = result_.tracking;
  status.summary(diagnostic_msgs::DiagnosticStatus::OK, "terrain pipeline running");
  if (!config_error_.empty()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "not running: " + config_error_);
  } else if (!model_error_.empty()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, model_error_);
  } else if (!mounting_error_.empty() && use_tracking_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, mounting_error_);
  } else if (frames_ == 0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no frame processed yet");
  } else if (last_total_ms_ > budget_ms) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   "processing slower than the expected frame rate");
  } else if (last_total_ms_ > 0.75 * budget_ms) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "processing close to the frame budget");
  } else if (result_.keypoints.size() < 50) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "few features (featureless view?)");
  } else if (use_tracking_ && (t.state == tracking::TrackingState::kLost ||
                               t.state == tracking::TrackingState::kReset)) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   std::string("tracking ") + toString(t.state) + ": " + t.failure);
  }
  status.add("frames processed", frames_);
  status.add("frames skipped (bad input)", skipped_);
  status.add("frames missing (stamp gaps)", gaps_);
  status.add("frames dropped (stale stamps)", stale_);
  status.add("time jumps back (tracking restarted)", time_jumps_);
  status.add("frames without stamp (not tracked)", unstamped_);
  status.add("frozen frames held", frozen_);
  status.add("frames with bad camera_info (not tracked)", bad_camera_info_);
  status.add("frames without a model (not processed)", without_model_);
  status.add("model", model_path_);
  if (pipeline_) {
    // What the label values mean: 1..N in this order (0 unknown).
    const common::ClassSet& classes = pipeline_->model().classes;
    std::string list;
    for (int label = 1; label <= classes.size(); ++label) {
      list += (label > 1 ? ", " : "") + std::to_string(label) + " " + classes.name(label);
    }
    status.add("label values", "0 unknown, " + list);
  }
  status.add("odom frame", odom_frame_);
  status.add("base frame", base_frame_.empty() ? std::string("(the camera's)") : base_frame_);
  status.add("odom level",
             std::string(!base_frame_.empty()    ? "the base frame's first pose"
                         : !odom_level_          ? "waiting for the ground plane"
                         : ground_level_.known() ? "from the ground plane"
                                                 : "taken as level (no ground seen)"));
  status.add("processing time last (ms)", last_total_ms_);
  status.add("processing time worst (ms)", worst_total_ms_);
  status.add("frame budget (ms)", expected_rate_ > 0 ? budget_ms : 0.0);
  status.add("expected rate (Hz)", expected_rate_);
  status.add("expected rate from",
             std::string(expected_rate_set_ ? "~expected_rate" : "the stamps"));
  status.add("features", result_.keypoints.size());
  status.add("classified", result_.classified);
  status.add("tracked", t.tracked);
  status.add("inliers", t.inliers);
  status.add("tracking state", std::string(toString(t.state)));
}

void TerrainNodelet::onImage(const sensor_msgs::ImageConstPtr& image,
                             const sensor_msgs::CameraInfoConstPtr& info) {
  processFrame(
      image->header, [&image](bool* false_colour) { return monoImage(*image, false_colour); },
      *info);
}

void TerrainNodelet::onCompressedImage(const sensor_msgs::CompressedImageConstPtr& image,
                                       const sensor_msgs::CameraInfoConstPtr& info) {
  processFrame(
      image->header,
      [&image](bool* false_colour) { return decodeCompressedImage(*image, false_colour); }, *info);
}

bool TerrainNodelet::admitStamp(const ros::Time& stamp) {
  const ros::Time clock = ros::Time::now();
  const bool clock_went_back = !last_clock_.isZero() && clock < last_clock_;
  last_clock_ = clock;
  if (last_stamp_.isZero() || stamp > last_stamp_) {
    if (!last_stamp_.isZero()) measureRate(stamp);
    if (!last_stamp_.isZero() && expected_rate_ > 0 &&
        (stamp - last_stamp_).toSec() > 1.5 / expected_rate_) {
      gaps_ += std::lround((stamp - last_stamp_).toSec() * expected_rate_) - 1;
    }
    last_stamp_ = stamp;
    return true;
  }
  if (clock_went_back || (last_stamp_ - stamp).toSec() > max_stamp_regression_) {
    // A bag that loops or was restarted: the old frames say nothing about the new ones.
    NODELET_WARN("ir_terrain: time went backwards (%.3f -> %.3f s): tracking restarts",
                 last_stamp_.toSec(), stamp.toSec());
    ++time_jumps_;
    pipeline_->resetTracking();
    // A new odom: its level comes from the ground again; poses held for the old one are dropped.
    ground_level_.reset();
    odom_level_.reset();
    held_poses_.clear();
    last_stamp_ = stamp;
    updater_->force_update();  // and restarts the diagnostics' schedule on the new clock
    return true;
  }
  ++stale_;
  NODELET_WARN_THROTTLE(5.0,
                        "ir_terrain: stale frame dropped: stamped %.3f s, not after the last "
                        "frame's %.3f s (%ld dropped so far)",
                        stamp.toSec(), last_stamp_.toSec(), stale_);
  return false;
}

void TerrainNodelet::measureRate(const ros::Time& stamp) {
  if (expected_rate_set_) return;
  const double interval = (stamp - last_stamp_).toSec();
  if (stamp_intervals_.size() < kRateIntervals) {
    stamp_intervals_.push_back(interval);
  } else {
    stamp_intervals_[next_interval_] = interval;
  }
  next_interval_ = (next_interval_ + 1) % kRateIntervals;
  if (stamp_intervals_.size() < 5) return;  // too few to tell a gap from the rate
  // The median: frames lost in transport (longer intervals) do not move it.
  std::vector<double> sorted = stamp_intervals_;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (median > 0) setExpectedRate(1.0 / median);
}

void TerrainNodelet::setExpectedRate(double rate) {
  expected_rate_ = rate;
  min_rate_ = 0.7 * rate;  // the input rate's diagnostics: an error outside 70-130 %
  max_rate_ = 1.3 * rate;
}

void TerrainNodelet::checkInputTopics() {
  // Images without camera_info never reach the callback (they are paired by stamp): say why
  // nothing happens, once the input has been quiet for a while.
  if (!subscribed_ || (ros::WallTime::now() - last_frame_wall_).toSec() < 3.0) return;
  const std::string image = compressed_input_ ? compressed_sub_.getTopic() : camera_sub_.getTopic();
  const std::string info = compressed_input_ ? info_sub_.getTopic() : camera_sub_.getInfoTopic();
  ros::master::V_TopicInfo topics;
  if (!ros::master::getTopics(topics)) return;
  bool have_image = false, have_info = false;
  for (const auto& t : topics) {
    have_image |= t.name == image;
    have_info |= t.name == info;
  }
  if (have_image && !have_info) {
    reportProblem("not processed: images are published on " + image +
                      " but nothing publishes their camera_info on " + info,
                  nullptr);
  } else if (have_image && frames_ + skipped_ == 0) {
    // (image_transport warns too when the stamps of the two never agree)
    reportProblem("not processed: no image on " + image +
                      " has had a camera_info with the "
                      "same stamp on " +
                      info + " yet",
                  nullptr);
  }
}

void TerrainNodelet::reportProblem(const std::string& problem, const std_msgs::Header* header) {
  long repeats = 0;
  if (!problems_.shouldReport(problem, &repeats)) return;
  char frame[64] = "";
  if (header) {
    std::snprintf(frame, sizeof(frame), "frame %u at %.3f ", header->seq, header->stamp.toSec());
  }
  const std::string more =
      repeats > 0 ? " (" + std::to_string(repeats) + " more since the last report)" : "";
  NODELET_ERROR("ir_terrain: %s%s%s", frame, problem.c_str(), more.c_str());
}

void TerrainNodelet::processFrame(const std_msgs::Header& header,
                                  const std::function<cv::Mat(bool*)>& decode,
                                  const sensor_msgs::CameraInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  input_rate_->tick();
  input_stamps_->tick(header.stamp);
  if (!pipeline_) {
    // The diagnostics say why (model_error_); the frame is counted, not processed.
    ++without_model_;
    updater_->update();
    return;
  }
  const bool stamped = !header.stamp.isZero();
  if (stamped && !admitStamp(header.stamp)) {
    updater_->update();
    return;
  }
  if (!stamped) {
    ++unstamped_;
    NODELET_WARN_THROTTLE(5.0, "ir_terrain: frame %u has no stamp (zero): labelled, not tracked",
                          header.seq);
  }
  bool track = use_tracking_ && stamped;
  // The labels' camera_info, when someone listens: of the intrinsics, or as it came.
  const bool info_wanted = camera_info_pub_.getNumSubscribers() > 0;
  sensor_msgs::CameraInfo labels_info;
  try {
    // The false-colour check samples each colour frame: only until it has warned.
    bool false_colour = false;
    const cv::Mat input = decode(false_colour_warned_ ? nullptr : &false_colour);
    if (false_colour && !false_colour_warned_) {
      false_colour_warned_ = true;
      NODELET_WARN(
          "ir_terrain: the colour image's channels differ (a false-colour palette?): it is taken "
          "by its luminance, which may not follow the scene's temperatures; set the camera "
          "driver to a grey palette or a mono encoding (warned once)");
    }
    if (crop_top_ + crop_bottom_ >= input.rows) {
      throw common::InvalidInput(
          "~crop_top + ~crop_bottom = " + std::to_string(crop_top_ + crop_bottom_) +
          " rows leave none of the image's " + std::to_string(input.rows));
    }
    // A view: the telemetry rows are left out, not copied around.
    const cv::Mat frame = input.rowRange(crop_top_, input.rows - crop_bottom_);
    // Bad intrinsics stop the tracking of this frame, not its labels (which then go out with
    // the camera_info as it came).
    common::CameraIntrinsics intrinsics;
    bool have_intrinsics = false;
    if (track || info_wanted) {
      try {
        intrinsics = intrinsicsFromCameraInfo(info, rectified_);
        // camera_info describes the frame as the camera sends it, telemetry rows included.
        if (intrinsics.width != input.cols || intrinsics.height != input.rows) {
          throw common::InvalidInput("camera_info is " + std::to_string(intrinsics.width) + "x" +
                                     std::to_string(intrinsics.height) +
                                     " (after binning and ROI), the image " +
                                     std::to_string(input.cols) + "x" + std::to_string(input.rows));
        }
        if (crop_top_ + crop_bottom_ > 0) {
          intrinsics = intrinsics.withRowsCropped(crop_top_, crop_bottom_);
          intrinsics.validate();
        }
        have_intrinsics = true;
      } catch (const common::Error& e) {
        if (track) {
          track = false;
          ++bad_camera_info_;
          reportProblem(std::string(e.what()) + ": frame labelled, not tracked", &header);
        }
      }
    }
    if (info_wanted) {
      labels_info = have_intrinsics ? cameraInfoOf(intrinsics, header) : info;
      labels_info.header = header;
    }
    if (track) {
      pipeline_->process(frame, header.stamp.toSec(), intrinsics, result_);
    } else {
      pipeline_->process(frame, result_);
    }
  } catch (const std::exception& e) {
    // Our errors, OpenCV's, and anything else (e.g. no memory for a huge frame): the frame is
    // skipped, the manager stays up.
    const bool opencv = dynamic_cast<const cv::Exception*>(&e) != nullptr;
    reportProblem(std::string(opencv ? "skipped: OpenCV: " : "skipped: ") + e.what(), &header);
    ++skipped_;
    updater_->update();
    return;
  }
  last_frame_wall_ = ros::WallTime::now();
  frozen_ += result_.frozen;
  ++frames_;
  last_total_ms_ = result_.times.total();
  worst_total_ms_ = std::max(worst_total_ms_, last_total_ms_);
  updater_->update();
  if (labels_pub_.getNumSubscribers() > 0) {
    labels_pub_.publish(
        cv_bridge::CvImage(header, enc::MONO8, result_.segmentation.labels).toImageMsg());
  }
  if (color_pub_.getNumSubscribers() > 0) {
    color_pub_.publish(
        cv_bridge::CvImage(header, enc::BGR8,
                           visualization::overlayLabels(result_.image8, result_.segmentation.labels,
                                                        pipeline_->model().classes, overlay_alpha_))
            .toImageMsg());
  }
  if (confidence_pub_.getNumSubscribers() > 0) {
    cv::Mat confidence8;
    result_.segmentation.confidence.convertTo(confidence8, CV_8U, 255.0);
    confidence_pub_.publish(cv_bridge::CvImage(header, enc::MONO8, confidence8).toImageMsg());
  }
  if (info_wanted) camera_info_pub_.publish(labels_info);
  if (track) {
    if (!odom_level_) ground_level_.add(result_.tracking.ground_up);
    publishPose(header, result_.tracking);
  }
  publishFeatures(header);
}

void TerrainNodelet::publishFeatures(const std_msgs::Header& header) {
  if (features_pub_.getNumSubscribers() > 0) {
    features_pub_.publish(toFeaturesMessage(header, result_, pipeline_->model().classes));
  }
  if (status_pub_.getNumSubscribers() > 0) status_pub_.publish(toStatusMessage(header, result_));
}

const tracking::CameraMounting* TerrainNodelet::mountingFor(const std::string& camera_frame) {
  // With a base frame the mounting is looked up once per camera frame (it is static); without
  // one the camera frame's parent is checked on every frame, since a URDF's may come later.
  if (mounting_ && mounting_frame_ == camera_frame && !base_frame_.empty()) return &*mounting_;
  std::string problem;
  if (base_frame_.empty()) {
    // The pose of the camera frame itself: it must not have a parent on tf already (a URDF's),
    // which a second one from here would fight.
    std::string parent;
    if (tf_buffer_->_getParent(camera_frame, ros::Time(0), parent) && parent != odom_frame_) {
      problem = "the camera frame '" + camera_frame + "' already has the parent '" + parent +
                "' on tf: set ~base_frame (e.g. base_link) to publish " + odom_frame_ +
                " -> base_frame instead";
    } else {
      // Decided once per odom (publishPose), so that odom never tilts under a running drive.
      if (!odom_level_) {
        odom_level_ = ground_level_.known()
                          ? tracking::CameraMounting::cameraLevelled(ground_level_.up())
                          : tracking::CameraMounting::cameraOnly();
      }
      mounting_ = odom_level_;
    }
  } else {
    try {
      const geometry_msgs::TransformStamped mount =
          tf_buffer_->lookupTransform(base_frame_, camera_frame, ros::Time(0));
      mounting_ = tracking::CameraMounting::onBase(tf2::transformToEigen(mount));
    } catch (const tf2::TransformException& e) {
      problem = "no transform from ~base_frame '" + base_frame_ + "' to the camera frame '" +
                camera_frame + "' on tf (the URDF or a static transform gives it): " + e.what();
    } catch (const common::Error& e) {
      problem = "the transform " + base_frame_ + " -> " + camera_frame + ": " + e.what();
    }
  }
  if (!problem.empty()) {
    mounting_error_ = "pose not published: " + problem + " (frames are labelled)";
    mounting_.reset();
    return nullptr;
  }
  if (mounting_frame_ != camera_frame) {
    NODELET_INFO("ir_terrain: the pose goes out as %s -> %s", odom_frame_.c_str(),
                 base_frame_.empty() ? camera_frame.c_str() : base_frame_.c_str());
  }
  mounting_frame_ = camera_frame;
  mounting_error_.clear();
  return &*mounting_;
}

void TerrainNodelet::publishPose(const std_msgs::Header& header, const tracking::TrackingFrame& t) {
  if (base_frame_.empty() && !odom_level_ && !ground_level_.known() &&
      held_poses_.size() < kMaxHeldPoses) {
    // Without a base frame, odom's level comes from the ground of the first frames: their poses
    // wait for it (a tenth of a second), then go out with their own stamps.
    held_poses_.push_back({header, t});
    return;
  }
  const tracking::CameraMounting* mounting = mountingFor(cameraFrameOf(header));
  if (!mounting) {
    reportProblem(mounting_error_, &header);
    held_poses_.clear();
    return;
  }
  if (!held_poses_.empty() && !ground_level_.known()) {
    NODELET_WARN(
        "ir_terrain: no ground plane in the first %zu frames: odom is the first camera "
        "pose taken as level (set ~base_frame with the camera's mounting on tf to "
        "give it its tilt)",
        held_poses_.size());
  }
  for (const HeldPose& held : held_poses_) sendPose(held.header, held.tracking, *mounting);
  held_poses_.clear();
  sendPose(header, t, *mounting);
}

void TerrainNodelet::sendPose(const std_msgs::Header& header, const tracking::TrackingFrame& t,
                              const tracking::CameraMounting& mounting) {
  const std::string& child = base_frame_.empty() ? cameraFrameOf(header) : base_frame_;
  if (publish_tf_) {
    geometry_msgs::TransformStamped tf = tf2::eigenToTransform(
        mounting.odomTChild(tf_predicted_ ? t.odom_T_camera_prior : t.odom_T_camera));
    tf.header.stamp = header.stamp;
    tf.header.frame_id = odom_frame_;
    tf.child_frame_id = child;
    tf_broadcaster_->sendTransform(tf);
  }
  if (odometry_pub_.getNumSubscribers() > 0) {
    odometry_pub_.publish(
        toOdometryMessage(header.stamp, odom_frame_, child, mounting.odometry(t)));
  }
  if (points_pub_.getNumSubscribers() > 0) {
    std::vector<Eigen::Vector3d> points;
    points.reserve(t.points_odom.size());
    for (const Eigen::Vector3d& p : t.points_odom) points.push_back(mounting.toOdom(p));
    points_pub_.publish(toPointCloudMessage(header.stamp, odom_frame_, points));
  }
  if (predicted_pub_.getNumSubscribers() > 0) {
    geometry_msgs::PoseStamped predicted;
    predicted.header.stamp = t.predicted_stamp > 0 ? ros::Time(t.predicted_stamp) : header.stamp;
    predicted.header.frame_id = odom_frame_;
    predicted.pose = tf2::toMsg(mounting.odomTChild(t.odom_T_camera_predicted));
    predicted_pub_.publish(predicted);
  }
}

}  // namespace ir_terrain::ros_io

PLUGINLIB_EXPORT_CLASS(ir_terrain::ros_io::TerrainNodelet, nodelet::Nodelet)
