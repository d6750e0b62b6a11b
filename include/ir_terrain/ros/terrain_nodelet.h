// ir_terrain/TerrainNodelet: subscribes to an IR camera (image + camera_info through
// image_transport), runs the terrain pipeline with the model named by ~model, and publishes
//   labels        mono8, values 0 (unknown) then the model's classes (1 grass 2 trees 3 road for
//                 the method's three), the input's header
//   labels_color  bgr8, the image with a colour overlay of the classes in the model's colours
//   confidence    mono8, the winning membership x 255
//   camera_info   of the three images (one pixel grid): the input's, binning, ROI and crop applied
// and, with tracking (~use_tracking, default true), the camera pose:
//   tf            ~odom_frame -> ~base_frame (base_link), the pose predicted for the image time
//                 (~tf_pose: predicted) or the filtered estimate. The camera's mounting
//                 ~base_frame -> camera frame (~camera_frame, default the image's frame_id) is
//                 looked up on tf (URDF, static transforms); odom is the base's first pose.
//                 ~base_frame empty: odom -> camera frame, odom the first camera pose with
//                 its pitch and roll over the ground (the first frames' ground planes; their
//                 poses go out once it is known, a tenth of a second later).
//   odometry      nav_msgs/Odometry of the same child frame: the filtered estimate with its
//                 covariance about odom's axes, the twist and its covariance in the child frame
//   pose_predicted  geometry_msgs/PoseStamped: the pose predicted for the next frame, stamped
//                 with the time it is predicted for
//   points        sensor_msgs/PointCloud2: this frame's triangulated points, odom frame
//   features      ir_terrain/TerrainFeatures: every feature with membership, track id and age
//   status        ir_terrain/TerrainStatus: counts, tracking state and per-stage times
// Takes mono8, 8UC1, mono16 and 16UC1 (16-bit through the gain control), and bgr8, rgb8, bgra8,
// rgba8 and yuv422 by their luminance (warned once when the channels differ: a false-colour
// palette); refuses other encodings with a throttled error naming them. ~crop_top and
// ~crop_bottom leave out rows (a Boson's or Lepton's telemetry lines): the outputs are of the
// cropped frame, and the intrinsics are camera_info's (of the whole frame) cropped to match.
// camera_info is read through image_geometry (binning and ROI): K and D for a raw image, whose
// keypoints the tracker undistorts (the labels stay in the input's pixels), or P for a rectified
// one (~rectified: true, e.g. image_proc's image_rect). Never
// throws out of a callback. With ~image_transport = compressed it takes sensor_msgs/CompressedImage
// on <image>/compressed (PNG 8/16-bit or JPEG, decoded with OpenCV) instead of the raw image. Time:
// a frame stamped at or before the last one (by less than ~max_stamp_regression) is stale and
// dropped; time going further back (a bag that loops or restarts, or /clock going back) restarts
// tracking. Frames stamped zero get labels but no tracking. All are counted in the diagnostics.
// Lazy subscription (as image_proc): the camera is subscribed only while an output has a
// subscriber, or always with ~always_subscribe, or while the pose goes out on tf.
// Start-up: a model that cannot be loaded leaves the nodelet up, without a pipeline, with an
// ERROR on /diagnostics naming the file and why, until ~reload_model or dynamic_reconfigure's
// `model` loads one. A start-up parameter it cannot use (~image_transport, ~tf_pose) is an
// ERROR on /diagnostics too, and the nodelet does not subscribe.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <boost/thread/recursive_mutex.hpp>

#include "ir_terrain/TerrainConfig.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/ros/problem_throttle.h"
#include "ir_terrain/tracking/camera_mounting.h"
#include "ir_terrain/tracking/ground_level.h"

namespace ir_terrain::ros_io {

class TerrainNodelet : public nodelet::Nodelet {
 public:
  TerrainNodelet() = default;

 private:
  void onInit() override;
  void onImage(const sensor_msgs::ImageConstPtr& image,
               const sensor_msgs::CameraInfoConstPtr& info);
  void onCompressedImage(const sensor_msgs::CompressedImageConstPtr& image,
                         const sensor_msgs::CameraInfoConstPtr& info);
  // Both inputs end here: time checks, `decode` (which may throw InvalidInput, and says whether
  // a colour frame was false colour), the rows cropped, the pipeline and the outputs.
  void processFrame(const std_msgs::Header& header, const std::function<cv::Mat(bool*)>& decode,
                    const sensor_msgs::CameraInfo& info);
  // Checks the frame's stamp against the last one: false for a stale frame (dropped).
  bool admitStamp(const ros::Time& stamp);
  pipeline::TerrainPipelineParams readParams(ros::NodeHandle& pnh) const;
  // The pipeline for `model`, with the parameters as they are now on the parameter server; the
  // features' settings are the model's unless they were set. Throws common::Error.
  void startPipeline(const std::shared_ptr<learning::TerrainModel>& model);
  // Without ~expected_rate: the camera's rate from the median interval between its last stamps.
  void measureRate(const ros::Time& stamp);
  void setExpectedRate(double rate);  // and the input rate diagnostics' window

  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraSubscriber camera_sub_;
  // ~image_transport = compressed: CompressedImage and CameraInfo, paired by stamp.
  bool compressed_input_ = false;
  bool subscribed_ = false;
  message_filters::Subscriber<sensor_msgs::CompressedImage> compressed_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  std::unique_ptr<
      message_filters::TimeSynchronizer<sensor_msgs::CompressedImage, sensor_msgs::CameraInfo>>
      compressed_sync_;
  image_transport::Publisher labels_pub_, color_pub_, confidence_pub_;
  // camera_info of the three images: the frame's intrinsics after binning, ROI and the rows
  // cropped, lens included (the labels are in the input's pixels).
  ros::Publisher camera_info_pub_;
  ros::Publisher odometry_pub_, predicted_pub_, points_pub_, features_pub_, status_pub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  std::unique_ptr<pipeline::TerrainPipeline> pipeline_;
  pipeline::FrameResult result_;
  double overlay_alpha_ = 0.45;
  bool use_tracking_ = true;
  bool publish_tf_ = true;
  bool tf_predicted_ = true;
  // Why the nodelet cannot run (a start-up parameter it cannot use): shown on /diagnostics.
  std::string config_error_;
  // Why there is no pipeline (the model at start-up could not be loaded), "" once there is one.
  std::string model_error_;
  // The features' settings follow the model (~hessian_threshold, ~cell_size_px not set).
  bool hessian_from_model_ = true, cell_size_from_model_ = true;
  ir_terrain::TerrainConfig config_;  // the last configuration dynamic_reconfigure applied
  std::string odom_frame_ = "odom", camera_frame_;
  ros::Time last_stamp_, last_clock_;
  double max_stamp_regression_ = 1.0;  // s
  bool always_subscribe_ = false;
  int queue_size_ = 1;                  // ~queue_size: the newest frame, not a backlog (latency)
  int crop_top_ = 0, crop_bottom_ = 0;  // ~crop_top, ~crop_bottom: telemetry rows left out
  bool rectified_ = false;  // ~rectified: the input is rectified (intrinsics from P, no D)
  bool false_colour_warned_ = false;
  bool ready_ = false;
  std::mutex connect_mutex_;  // guards the camera subscription against connect callbacks

  // dynamic_reconfigure of the runtime parameters (cfg/Terrain.cfg).
  std::unique_ptr<dynamic_reconfigure::Server<ir_terrain::TerrainConfig>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;

  // Diagnostics: input rate and stamps, processing time, counts, tracking state, drops.
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> input_rate_;
  std::unique_ptr<diagnostic_updater::TimeStampStatus> input_stamps_;
  // The camera's frame rate: ~expected_rate, or measured from the stamps (0 until measured).
  double expected_rate_ = 0, min_rate_ = 0, max_rate_ = 0;
  bool expected_rate_set_ = false;
  std::vector<double> stamp_intervals_;  // the last ones, s, for the measured rate
  size_t next_interval_ = 0;
  ros::WallTimer diagnostics_timer_;
  ros::Time last_diagnostics_clock_;
  long frames_ = 0, skipped_ = 0, gaps_ = 0, stale_ = 0, time_jumps_ = 0, unstamped_ = 0,
       frozen_ = 0, bad_camera_info_ = 0, without_model_ = 0;
  ProblemThrottle problems_;  // errors about the input, throttled per kind
  ros::WallTime last_frame_wall_;
  // An error about the input, throttled per kind of problem; `header`: of the frame, if any.
  void reportProblem(const std::string& problem, const std_msgs::Header* header);
  void checkInputTopics();
  double last_total_ms_ = 0, worst_total_ms_ = 0;

  // The pose outputs of a tracked frame: held while the ground level is not known yet (no base
  // frame), then sent with those held before it.
  void publishPose(const std_msgs::Header& header, const tracking::TrackingFrame& t);
  void sendPose(const std_msgs::Header& header, const tracking::TrackingFrame& t,
                const tracking::CameraMounting& mounting);
  // ~camera_frame, or else the image's frame_id.
  const std::string& cameraFrameOf(const std_msgs::Header& header) const {
    return camera_frame_.empty() ? header.frame_id : camera_frame_;
  }
  // Without a base frame: odom's level from the first frames' ground planes.
  tracking::GroundLevel ground_level_;
  std::optional<tracking::CameraMounting> odom_level_;  // the camera-only mounting, once decided
  struct HeldPose {
    std_msgs::Header header;
    tracking::TrackingFrame tracking;
  };
  std::vector<HeldPose> held_poses_;
  // At most a second at 30 Hz; then odom is the first pose taken as level (warned).
  static constexpr size_t kMaxHeldPoses = 30;
  // The mounting of the frame's camera: cameraOnly without ~base_frame, else looked up on tf
  // (once per camera frame). Null, with mounting_error_ saying why, when tf does not have it.
  const tracking::CameraMounting* mountingFor(const std::string& camera_frame);
  std::string base_frame_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::optional<tracking::CameraMounting> mounting_;
  std::string mounting_frame_;  // the camera frame mounting_ is for
  std::string mounting_error_;  // why the pose is not published, "" when it is
  void updateSubscription();
  void updateSubscriptionLocked();
  /// Someone subscribes to one of the outputs (the publishers of every topic).
  bool anyoneListens() const;
  void publishFeatures(const std_msgs::Header& header);
  void diagnosePipeline(diagnostic_updater::DiagnosticStatusWrapper& status);
  void onReconfigure(ir_terrain::TerrainConfig& config, uint32_t level);
  // The runtime parameters of `config` into the pipeline (which must exist; mutex_ held).
  void applyConfig(const ir_terrain::TerrainConfig& config);
  bool hasPipeline();
  // ~hessian_threshold and ~cell_size_px into `config`.
  void readFeatureSettings(ir_terrain::TerrainConfig& config);
  // Loads `path` as the new model; false (and the old model kept) when it cannot be used.
  bool reloadModel(const std::string& path, std::string* message);
  bool onReloadModel(std_srvs::Trigger::Request& request, std_srvs::Trigger::Response& response);
  ros::ServiceServer reload_service_;
  std::string model_path_;
  std::mutex mutex_;
};

}  // namespace ir_terrain::ros_io
