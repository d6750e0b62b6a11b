// Plays the simulator's bag with rosbag play and checks what a subscriber sees: every image
// with its camera_info and ground-truth tf (the camera and the rover's base_link), stamped at the
// recorded rate, arriving in real time, and the camera's mounting on /tf_static, latched.
// The bag starts paused (simulator_bag.test) and is resumed once every subscription here is
// connected to the player.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <cmath>

#include <map>
#include <mutex>
#include <vector>

#include "wait_for.h"

namespace {

using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;

struct Recorder {
  std::mutex mutex;
  std::vector<ros::Time> image_stamps, info_stamps;
  std::vector<ros::WallTime> image_arrivals;
  std::map<ros::Time, geometry_msgs::TransformStamped> gt_tf, base_gt_tf;
  std::vector<geometry_msgs::TransformStamped> mounting;  // base_link -> ir_optical
  std::string encoding, frame_id;
  unsigned width = 0, height = 0;
  double fx = 0;
};

TEST(SimulatorBag, PlaysImagesCameraInfoAndTfAtTheRecordedRate) {
  ros::NodeHandle nh, pnh("~");
  const int expected_frames = pnh.param("expected_frames", 60);
  const double expected_rate = pnh.param("expected_rate", 30.0);
  Recorder rec;
  auto image_sub = nh.subscribe<sensor_msgs::Image>(
      "/ir/image_raw", 100, [&](const sensor_msgs::ImageConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        rec.image_stamps.push_back(m->header.stamp);
        rec.image_arrivals.push_back(ros::WallTime::now());
        rec.encoding = m->encoding;
        rec.frame_id = m->header.frame_id;
        rec.width = m->width;
        rec.height = m->height;
      });
  auto info_sub = nh.subscribe<sensor_msgs::CameraInfo>(
      "/ir/camera_info", 100, [&](const sensor_msgs::CameraInfoConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        rec.info_stamps.push_back(m->header.stamp);
        rec.fx = m->K[0];
      });
  auto tf_sub =
      nh.subscribe<tf2_msgs::TFMessage>("/tf", 100, [&](const tf2_msgs::TFMessageConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        for (const auto& t : m->transforms) {
          if (t.header.frame_id == "world" && t.child_frame_id == "ir_optical_gt") {
            rec.gt_tf[t.header.stamp] = t;
          } else if (t.header.frame_id == "world" && t.child_frame_id == "base_link_gt") {
            rec.base_gt_tf[t.header.stamp] = t;
          }
        }
      });
  auto tf_static_sub = nh.subscribe<tf2_msgs::TFMessage>(
      "/tf_static", 10, [&](const tf2_msgs::TFMessageConstPtr& m) {
        std::lock_guard<std::mutex> lock(rec.mutex);
        for (const auto& t : m->transforms) {
          if (t.header.frame_id == "base_link" && t.child_frame_id == "ir_optical") {
            rec.mounting.push_back(t);
          }
        }
      });

  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(waitFor(
      [&] {
        return image_sub.getNumPublishers() > 0 && info_sub.getNumPublishers() > 0 &&
               tf_sub.getNumPublishers() > 0 && tf_static_sub.getNumPublishers() > 0;
      },
      30.0,
      "the player connected to our /ir/image_raw, /ir/camera_info, /tf and /tf_static "
      "subscribers"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(rec.mutex);
        return static_cast<int>(rec.image_stamps.size()) >= expected_frames &&
               static_cast<int>(rec.gt_tf.size()) >= expected_frames &&
               static_cast<int>(rec.base_gt_tf.size()) >= expected_frames &&
               !rec.mounting.empty() && rec.info_stamps.size() >= rec.image_stamps.size();
      },
      60.0, std::to_string(expected_frames) + " images, their camera_info and tf"));
  spinner.stop();

  std::lock_guard<std::mutex> lock(rec.mutex);
  ASSERT_EQ(static_cast<int>(rec.image_stamps.size()), expected_frames);
  EXPECT_EQ(rec.encoding, "mono8");
  EXPECT_EQ(rec.frame_id, "ir_optical");
  EXPECT_EQ(rec.width, 640u);
  EXPECT_EQ(rec.height, 512u);
  EXPECT_GT(rec.fx, 600.0);
  ASSERT_EQ(rec.info_stamps.size(), rec.image_stamps.size());
  EXPECT_EQ(rec.info_stamps, rec.image_stamps);
  // Recorded rate: stamps exactly 1 / rate apart.
  for (size_t i = 1; i < rec.image_stamps.size(); ++i) {
    EXPECT_NEAR((rec.image_stamps[i] - rec.image_stamps[i - 1]).toSec(), 1.0 / expected_rate, 1e-6);
  }
  // Played in real time: the arrival rate matches the recorded one.
  const double span = (rec.image_arrivals.back() - rec.image_arrivals.front()).toSec();
  const double arrival_rate = (rec.image_arrivals.size() - 1) / span;
  EXPECT_NEAR(arrival_rate, expected_rate, 0.15 * expected_rate);
  // A ground-truth transform at every image stamp, with a unit quaternion at camera height.
  for (const auto& stamp : rec.image_stamps) {
    const auto it = rec.gt_tf.find(stamp);
    ASSERT_NE(it, rec.gt_tf.end()) << "no tf at " << stamp;
    const auto& q = it->second.transform.rotation;
    EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 1e-6);
    EXPECT_NEAR(it->second.transform.translation.z, 1.6, 0.2);
  }
  // The mounting, once (latched): the camera 1.6 m above base_link, looking 7 deg down along
  // its x axis; the true base on the ground below the camera, z up within the bumps (1 deg).
  ASSERT_EQ(rec.mounting.size(), 1u);
  const Eigen::Isometry3d base_T_camera = tf2::transformToEigen(rec.mounting.front());
  EXPECT_NEAR(base_T_camera.translation().z(), 1.6, 1e-9);
  const Eigen::Vector3d optical_axis = base_T_camera.linear().col(2);
  EXPECT_NEAR(std::asin(-optical_axis.z()) * 180.0 / M_PI, 7.0, 1e-6);
  EXPECT_NEAR(optical_axis.x(), std::cos(7.0 * M_PI / 180.0), 1e-6);
  for (const auto& stamp : rec.image_stamps) {
    ASSERT_TRUE(rec.base_gt_tf.count(stamp)) << "no base_link_gt at " << stamp;
    const Eigen::Isometry3d world_T_base = tf2::transformToEigen(rec.base_gt_tf.at(stamp));
    const Eigen::Isometry3d world_T_camera = tf2::transformToEigen(rec.gt_tf.at(stamp));
    EXPECT_TRUE((world_T_base * base_T_camera).isApprox(world_T_camera, 1e-6))
        << "base_link_gt and the mounting do not give the true camera at " << stamp;
    EXPECT_NEAR(world_T_base.translation().z(), 0.0, 0.1);
    EXPECT_GT(world_T_base.linear()(2, 2), std::cos(3.0 * M_PI / 180.0));
  }
}

}  // namespace
