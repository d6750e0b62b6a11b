// The nodelet on a rover (rover_frames.test): the camera mounted on base_link by a URDF through
// robot_state_publisher, the nodelet with ~base_frame = base_link on the simulated drive's bag.
// Checks the tf tree (one parent per frame, the camera's parent from the URDF), that
// odom -> base_link starts at the identity and stays level on the simulator's flat ground, that
// it follows the ground truth (the simulator's camera pose carried to the base through the same
// mounting), and the frames and covariances of `odometry`.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "wait_for.h"

namespace {

using ir_terrain::test::connected;
using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

double angleDeg(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI;
}

TEST(RoverFrames, OdomToBaseLinkFromTheCameraTheUrdfMounts) {
  ros::NodeHandle nh, pnh("~");
  const int expected_frames = pnh.param("expected_frames", 60);
  std::mutex mutex;
  std::map<std::string, std::set<std::string>> parents;  // every child on /tf and /tf_static
  std::map<long, Eigen::Isometry3d> odom_T_base, world_T_camera_truth;
  std::vector<nav_msgs::Odometry> odometry;
  auto record = [&](const tf2_msgs::TFMessageConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& t : m->transforms) {
      parents[t.child_frame_id].insert(t.header.frame_id);
      const long key = std::lround(t.header.stamp.toSec() * 1000);
      if (t.header.frame_id == "odom" && t.child_frame_id == "base_link") {
        odom_T_base[key] = tf2::transformToEigen(t);
      } else if (t.header.frame_id == "world" && t.child_frame_id == "ir_optical_gt") {
        world_T_camera_truth[key] = tf2::transformToEigen(t);
      }
    }
  };
  auto tf_sub = nh.subscribe<tf2_msgs::TFMessage>("/tf", 500, record);
  auto tf_static_sub = nh.subscribe<tf2_msgs::TFMessage>("/tf_static", 50, record);
  auto odometry_sub =
      nh.subscribe<nav_msgs::Odometry>("/odometry", 200, [&](const nav_msgs::OdometryConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        odometry.push_back(*m);
      });
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  ros::AsyncSpinner spinner(2);
  spinner.start();

  ASSERT_TRUE(
      waitForNodelet("/manager", "/terrain", {"/odometry"}, {"/terrain/reload_model"}, 30.0));
  const std::string me = ros::this_node::getName();
  ASSERT_TRUE(waitFor(
      [&] {
        return connected("/player", "/ir/image_raw", "/manager") &&
               connected("/player", "/ir/camera_info", "/manager") &&
               connected("/player", "/tf", me) && connected("/manager", "/odometry", me) &&
               buffer.canTransform("base_link", "ir_optical", ros::Time(0));
      },
      30.0, "the player and the nodelet connected, and the URDF's mounting on tf"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return static_cast<int>(odom_T_base.size()) >= expected_frames &&
               static_cast<int>(odometry.size()) >= expected_frames &&
               static_cast<int>(world_T_camera_truth.size()) >= expected_frames;
      },
      90.0, "odom -> base_link, odometry and the ground truth of every frame"));
  const Eigen::Isometry3d base_T_camera =
      tf2::transformToEigen(buffer.lookupTransform("base_link", "ir_optical", ros::Time(0)));
  spinner.stop();
  std::lock_guard<std::mutex> lock(mutex);

  // The tree: one parent per frame; the camera's is the URDF's, base_link's is odom.
  for (const auto& [child, of] : parents) {
    std::string list;
    for (const std::string& p : of) list += " " + p;
    EXPECT_EQ(of.size(), 1u) << child << " has the parents" << list;
  }
  EXPECT_EQ(parents["ir_optical"], std::set<std::string>{"ir_link"});
  EXPECT_EQ(parents["base_link"], std::set<std::string>{"odom"});

  // odom is the base's first pose; the base stays level (flat ground, bumps of 1 deg) since the
  // URDF's tilt is the simulated camera's; it follows the truth carried through the mounting.
  ASSERT_EQ(static_cast<int>(odom_T_base.size()), expected_frames);
  const Eigen::Isometry3d& first = odom_T_base.begin()->second;
  EXPECT_TRUE(first.isApprox(Eigen::Isometry3d::Identity(), 1e-6)) << first.matrix();
  const Eigen::Isometry3d camera_T_base = base_T_camera.inverse();
  ASSERT_TRUE(world_T_camera_truth.count(odom_T_base.begin()->first));
  const Eigen::Isometry3d truth0 =
      world_T_camera_truth.at(odom_T_base.begin()->first) * camera_T_base;
  double worst_tilt = 0, worst_rotation = 0, path = 0, path_truth = 0;
  Eigen::Isometry3d previous = first, previous_truth = Eigen::Isometry3d::Identity();
  Eigen::Vector3d last_error = Eigen::Vector3d::Zero();
  for (const auto& [key, base] : odom_T_base) {
    ASSERT_TRUE(base.matrix().allFinite());
    ASSERT_TRUE(world_T_camera_truth.count(key)) << "no ground truth at " << key;
    const Eigen::Isometry3d truth = truth0.inverse() * world_T_camera_truth.at(key) * camera_T_base;
    const Eigen::Vector3d up = base.linear() * Eigen::Vector3d::UnitZ();
    worst_tilt = std::max(worst_tilt, std::acos(std::clamp(up.z(), -1.0, 1.0)) * 180.0 / M_PI);
    worst_rotation = std::max(worst_rotation, angleDeg(base.linear().transpose() * truth.linear()));
    path += (base.translation() - previous.translation()).norm();
    path_truth += (truth.translation() - previous_truth.translation()).norm();
    last_error = base.translation() - truth.translation();
    previous = base;
    previous_truth = truth;
  }
  std::printf(
      "rover frames: base tilt worst %.2f deg, rotation error worst %.2f deg, path %.2f m "
      "(truth %.2f m), end position error %.2f m\n",
      worst_tilt, worst_rotation, path, path_truth, last_error.norm());
  RecordProperty("worst_tilt_deg", std::to_string(worst_tilt));
  RecordProperty("worst_rotation_error_deg", std::to_string(worst_rotation));
  RecordProperty("end_position_error_m", std::to_string(last_error.norm()));
  EXPECT_LT(worst_tilt, 3.0) << "odom is not level: the mounting's tilt is not carried";
  EXPECT_LT(worst_rotation, 2.0);
  EXPECT_NEAR(path, path_truth, 0.1 * path_truth);
  EXPECT_LT(last_error.norm(), 0.1 * path_truth);

  // odometry: the base's, about odom's axes; covariances symmetric with positive variances once
  // the filters run.
  ASSERT_GE(odometry.size(), 5u);
  for (size_t i = 0; i < odometry.size(); ++i) {
    const nav_msgs::Odometry& o = odometry[i];
    EXPECT_EQ(o.header.frame_id, "odom");
    EXPECT_EQ(o.child_frame_id, "base_link");
    if (i < 3) continue;
    for (int r = 0; r < 6; ++r) {
      EXPECT_GT(o.pose.covariance[6 * r + r], 0.0) << "frame " << i << ", pose variance " << r;
      EXPECT_GT(o.twist.covariance[6 * r + r], 0.0) << "frame " << i << ", twist variance " << r;
      for (int c = 0; c < r; ++c) {
        const double scale = std::sqrt(o.pose.covariance[6 * r + r] * o.pose.covariance[6 * c + c]);
        EXPECT_NEAR(o.pose.covariance[6 * r + c], o.pose.covariance[6 * c + r], 1e-9 * scale);
      }
    }
  }
}

}  // namespace
