// Writes a simulated or recorded drive into a rosbag as a rover would record it:
// sensor_msgs/Image on <ns>/image_raw, sensor_msgs/CameraInfo on <ns>/camera_info, and the
// ground-truth poses on /tf as world -> <frame_id>_gt (the camera) and world -> base_link_gt
// (the rover), all stamped with the image time; and once, latched on /tf_static, the camera's
// mounting base_link -> <frame_id> (as a URDF through robot_state_publisher gives it) and
// world -> odom, where the nodelet's odom starts (the base's first pose; without a base frame,
// the first camera pose levelled).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/stamped_pose.h"

namespace rosbag {
class Bag;
}

namespace ir_terrain::ros_io {

struct DriveBagTopics {
  std::string camera_ns = "/ir";
  std::string frame_id = "ir_optical";
  std::string world_frame = "world";
  std::string ground_truth_frame = "ir_optical_gt";
  std::string odom_frame = "odom";       ///< empty: no world -> odom on /tf_static
  std::string base_frame = "base_link";  ///< empty: no base (the camera alone, no mounting)
  std::string base_ground_truth_frame = "base_link_gt";
};

class DriveBagWriter {
 public:
  /// `base_T_camera`: the camera's mounting on the base (DriveParams::baseTCamera()).
  DriveBagWriter(const std::string& path, const common::CameraIntrinsics& intrinsics,
                 const Eigen::Isometry3d& base_T_camera, const DriveBagTopics& topics = {});
  ~DriveBagWriter();

  /// Writes one frame (CV_8UC1 as mono8, CV_16UC1 as mono16) with its camera_info and tf.
  void write(const cv::Mat& image, const common::StampedPose& pose);

 private:
  std::unique_ptr<rosbag::Bag> bag_;
  common::CameraIntrinsics intrinsics_;
  Eigen::Isometry3d base_T_camera_;
  DriveBagTopics topics_;
  unsigned seq_ = 0;
};

}  // namespace ir_terrain::ros_io
