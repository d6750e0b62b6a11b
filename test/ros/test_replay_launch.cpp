// replay.launch wiring: on simulated time from rosbag play --clock, the nodelet answers the
// bag's frames at the input rate, with labels, status and the rover's pose on tf (odom ->
// base_link, the camera mounted by the bag's /tf_static). The bag starts
// paused (replay_launch.test): the test resumes it once the nodelet and every subscription here
// are connected.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "ir_terrain/TerrainStatus.h"
#include "wait_for.h"

namespace {

using ir_terrain::test::connected;
using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

// launch/ir_terrain.launch with camera ir: everything under /ir/terrain.
const std::string kNs = "/ir/terrain";
const std::string kManager = kNs + "/ir_terrain_manager";
const std::string kNodelet = kNs + "/ir_terrain";

TEST(ReplayLaunch, AnswersTheBagOnSimulatedTime) {
  ros::NodeHandle nh, pnh("~");
  const int expected_frames = pnh.param("expected_frames", 60);
  const double expected_rate = pnh.param("expected_rate", 30.0);
  // Without ~expected_rate (replay.launch's parameters) the nodelet measures the bag's rate.
  const bool rate_from_stamps = pnh.param("rate_from_stamps", true);
  std::mutex mutex;
  std::vector<ros::Time> label_stamps;
  std::set<ros::Time> tf_stamps, status_stamps;
  size_t clouds = 0, points = 0;
  std::string cloud_frame;
  auto cloud_sub = nh.subscribe<sensor_msgs::PointCloud2>(
      kNs + "/points", 100, [&](const sensor_msgs::PointCloud2ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        ++clouds;
        points += static_cast<size_t>(m->width) * m->height;
        cloud_frame = m->header.frame_id;
      });
  std::map<std::string, diagnostic_msgs::DiagnosticStatus> diagnostics;
  auto diag = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& s : m->status) diagnostics[s.name] = s;
      });
  auto labels = nh.subscribe<sensor_msgs::Image>(kNs + "/labels", 100,
                                                 [&](const sensor_msgs::ImageConstPtr& m) {
                                                   std::lock_guard<std::mutex> lock(mutex);
                                                   label_stamps.push_back(m->header.stamp);
                                                 });
  std::vector<ros::Time> predicted_stamps;
  auto predicted = nh.subscribe<geometry_msgs::PoseStamped>(
      kNs + "/pose_predicted", 100, [&](const geometry_msgs::PoseStampedConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        predicted_stamps.push_back(m->header.stamp);
      });
  auto status = nh.subscribe<ir_terrain::TerrainStatus>(
      kNs + "/status", 100, [&](const ir_terrain::TerrainStatusConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        status_stamps.insert(m->header.stamp);
      });
  auto tf =
      nh.subscribe<tf2_msgs::TFMessage>("/tf", 200, [&](const tf2_msgs::TFMessageConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& t : m->transforms) {
          // ir_terrain.launch's base_frame, mounted by the bag's /tf_static.
          if (t.header.frame_id == "odom" && t.child_frame_id == "base_link") {
            tf_stamps.insert(t.header.stamp);
          }
        }
      });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(waitForNodelet(kManager, kNodelet,
                             {kNs + "/labels", kNs + "/status", kNs + "/points"},
                             {kNodelet + "/reload_model"}, 30.0));
  const std::string me = ros::this_node::getName();
  ASSERT_TRUE(waitFor(
      [&] {
        return connected("/player", "/ir/image_raw", kManager) &&
               connected("/player", "/ir/camera_info", kManager) &&
               connected(kManager, kNs + "/labels", me) &&
               connected(kManager, kNs + "/status", me) &&
               connected(kManager, kNs + "/points", me) && connected(kManager, "/tf", me) &&
               connected(kManager, "/diagnostics", me) &&
               connected(kManager, kNs + "/pose_predicted", me);
      },
      30.0, "the player connected to the nodelet, and the nodelet to us"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));
  // Every output of every frame, and the diagnostics of the pipeline and the input rate.
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        bool pipeline = false, rate = false;
        for (const auto& [name, s] : diagnostics) {
          pipeline |= name.find("pipeline") != std::string::npos;
          rate |= name.find("Frequency") != std::string::npos;
        }
        const int n = expected_frames;
        return static_cast<int>(label_stamps.size()) >= n &&
               static_cast<int>(tf_stamps.size()) >= n &&
               static_cast<int>(status_stamps.size()) >= n && static_cast<int>(clouds) >= n - 2 &&
               static_cast<int>(predicted_stamps.size()) >= n && pipeline && rate;
      },
      60.0, "the outputs of all " + std::to_string(expected_frames) + " frames and diagnostics"));
  spinner.stop();
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_TRUE(ros::Time::isSimTime()) << "replay.launch must set use_sim_time";
  ASSERT_EQ(static_cast<int>(label_stamps.size()), expected_frames);
  // Outputs at the input rate: consecutive label stamps one frame apart.
  for (size_t i = 1; i < label_stamps.size(); ++i) {
    EXPECT_NEAR((label_stamps[i] - label_stamps[i - 1]).toSec(), 1.0 / expected_rate, 1e-3);
  }
  EXPECT_EQ(static_cast<int>(tf_stamps.size()), expected_frames);
  // pose_predicted is for the next frame: stamped one frame after its image (the first frame,
  // with nothing to predict with, at its own time).
  ASSERT_EQ(predicted_stamps.size(), label_stamps.size());
  EXPECT_EQ(predicted_stamps[0], label_stamps[0]);
  for (size_t i = 1; i < predicted_stamps.size(); ++i) {
    EXPECT_NEAR((predicted_stamps[i] - label_stamps[i]).toSec(), 1.0 / expected_rate, 1e-3)
        << "pose_predicted of frame " << i;
  }
  EXPECT_EQ(static_cast<int>(status_stamps.size()), expected_frames);
  // Triangulated points in the odom frame, hundreds per frame once tracking runs.
  EXPECT_GE(static_cast<int>(clouds), expected_frames - 2);
  EXPECT_EQ(cloud_frame, "odom");
  EXPECT_GT(points, 100u * static_cast<size_t>(expected_frames) / 2);
  // Diagnostics: the pipeline's status with its figures, and the input rate.
  bool pipeline_seen = false, rate_seen = false;
  for (const auto& [name, s] : diagnostics) {
    if (name.find("pipeline") != std::string::npos) {
      pipeline_seen = true;
      EXPECT_LE(s.level, diagnostic_msgs::DiagnosticStatus::WARN) << s.message;
      std::map<std::string, std::string> values;
      for (const auto& kv : s.values) values[kv.key] = kv.value;
      EXPECT_TRUE(values.count("frames processed"));
      if (rate_from_stamps) {
        EXPECT_EQ(values["expected rate from"], "the stamps");
        EXPECT_NEAR(std::atof(values["expected rate (Hz)"].c_str()), expected_rate,
                    0.01 * expected_rate)
            << "the rate measured from the stamps";
        // A camera at its own rate has no gaps between its frames.
        EXPECT_EQ(values["frames missing (stamp gaps)"], "0");
      }
    }
    if (name.find("Frequency") != std::string::npos) {
      rate_seen = true;
      std::map<std::string, std::string> values;
      for (const auto& kv : s.values) values[kv.key] = kv.value;
      std::printf("input rate: level %d (%s), %s Hz in a window of %s s\n", s.level,
                  s.message.c_str(), values["Actual frequency (Hz)"].c_str(),
                  values["Duration of window (s)"].c_str());
      if (rate_from_stamps) {
        EXPECT_EQ(s.level, diagnostic_msgs::DiagnosticStatus::OK)
            << "the input rate: " << s.message << " at " << values["Actual frequency (Hz)"]
            << " Hz, the bag's " << expected_rate << " Hz";
      }
    }
  }
  EXPECT_TRUE(pipeline_seen) << "no pipeline diagnostics on /diagnostics";
  EXPECT_TRUE(rate_seen) << "no input rate diagnostics on /diagnostics";
}

}  // namespace
