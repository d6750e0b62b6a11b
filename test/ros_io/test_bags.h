// Small camera bags written with rosbag for the tests of the ROS layer's bag tools: kFrames
// frames of 64x48 at 10 Hz on /ir/image_raw (raw, or compressed as image_transport writes it),
// camera_info beside them, and the camera's motion on /tf below a static mounting.
#pragma once

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <cmath>
#include <string>

#include <cv_bridge/cv_bridge.h>
#include <Eigen/Geometry>

#include "ir_terrain/ros/camera_info_conversion.h"
#include "ir_terrain/ros/image_conversion.h"

namespace ir_terrain::test {

namespace enc = sensor_msgs::image_encodings;

constexpr int kFrames = 30;
constexpr double kStart = 100.0, kDt = 0.1;  // 10 Hz
constexpr double kStep = 0.1;                // metres the camera moves per frame

inline common::CameraIntrinsics intrinsics(int width = 64, int height = 48) {
  common::CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 60;
  k.cx = width / 2.0;
  k.cy = height / 2.0;
  k.camera_name = "test_ir";
  return k;
}

// Frame i: a ramp that moves with i, so that every frame differs from the others.
inline cv::Mat frameImage(int i, int depth, cv::Size size = {64, 48}) {
  cv::Mat image(size, CV_MAKETYPE(depth, 1));
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const int v = (r * 3 + c * 2 + i * 7) & 0xff;
      if (depth == CV_16U) {
        image.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(20000 + 40 * v);
      } else {
        image.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(v);
      }
    }
  }
  return image;
}

// The camera drives along the optical z axis (forward) at kStep per frame and yaws 1 deg each.
inline Eigen::Isometry3d worldTCamera(int i) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0.3, -0.2, kStep * i);
  t.linear() = Eigen::AngleAxisd(i * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return t;
}

struct BagSpec {
  std::string codec;  // "" raw, "png", "jpeg"
  int depth = CV_8U;
  bool camera_info = true;
  bool tf = true;
  int odd_size_frame = -1;   // this frame gets another size
  std::string second_topic;  // another image topic beside /ir/image_raw
};

inline std::string writeBag(const std::string& name, const BagSpec& spec) {
  const std::string path = testing::TempDir() + "/" + name + ".bag";
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  if (spec.tf) {
    // The mounting on /tf_static, the base's motion on /tf: the pose chains through both.
    tf2_msgs::TFMessage mounting;
    geometry_msgs::TransformStamped m = tf2::eigenToTransform(Eigen::Isometry3d::Identity());
    m.header.stamp = ros::Time(kStart);
    m.header.frame_id = "base_gt";
    m.child_frame_id = "ir_optical_gt";
    mounting.transforms.push_back(m);
    bag.write("/tf_static", ros::Time(kStart), mounting);
  }
  for (int i = 0; i < kFrames; ++i) {
    const ros::Time stamp(kStart + i * kDt);
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = "ir_optical";
    const cv::Size size = i == spec.odd_size_frame ? cv::Size(32, 24) : cv::Size(64, 48);
    const cv::Mat image = frameImage(i, spec.depth, size);
    const sensor_msgs::Image raw =
        *cv_bridge::CvImage(header, spec.depth == CV_16U ? enc::MONO16 : enc::MONO8, image)
             .toImageMsg();
    if (spec.codec.empty()) {
      bag.write("/ir/image_raw", stamp, raw);
    } else {
      bag.write("/ir/image_raw/compressed", stamp, ros_io::encodeCompressedImage(raw, spec.codec));
    }
    if (!spec.second_topic.empty()) bag.write(spec.second_topic, stamp, raw);
    if (spec.camera_info) bag.write("/ir/camera_info", stamp, ros_io::cameraInfoOf(intrinsics(), header));
    if (spec.tf) {
      tf2_msgs::TFMessage motion;
      geometry_msgs::TransformStamped t = tf2::eigenToTransform(worldTCamera(i));
      t.header.stamp = stamp;
      t.header.frame_id = "world";
      t.child_frame_id = "base_gt";
      motion.transforms.push_back(t);
      bag.write("/tf", stamp, motion);
    }
  }
  bag.close();
  return path;
}

}  // namespace ir_terrain::test
