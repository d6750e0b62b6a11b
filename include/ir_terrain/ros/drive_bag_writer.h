// Writes a simulated or recorded drive into a rosbag as a camera driver would publish it:
// sensor_msgs/Image on <ns>/image_raw, sensor_msgs/CameraInfo on <ns>/camera_info, and the
// ground-truth camera pose on /tf as world -> <frame_id>_gt, all stamped with the image time;
// and once, latched on /tf_static, world -> odom: where the tracker's odom frame starts.
#pragma once

#include <memory>
#include <string>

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
  std::string odom_frame = "odom";  ///< empty: no world -> odom on /tf_static
};

class DriveBagWriter {
 public:
  DriveBagWriter(const std::string& path, const common::CameraIntrinsics& intrinsics,
                 const DriveBagTopics& topics = {});
  ~DriveBagWriter();

  /// Writes one frame (CV_8UC1 as mono8, CV_16UC1 as mono16) with its camera_info and tf.
  void write(const cv::Mat& image, const common::StampedPose& pose);

 private:
  std::unique_ptr<rosbag::Bag> bag_;
  common::CameraIntrinsics intrinsics_;
  DriveBagTopics topics_;
  unsigned seq_ = 0;
};

}  // namespace ir_terrain::ros_io
