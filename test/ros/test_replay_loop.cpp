// A bag played with --loop (replay.launch loop:=true): at each restart /clock and the image
// stamps jump back. The nodelet restarts tracking (status "initializing" at the first frame of
// the new pass, diagnostics count the jump), answers every frame of the next pass, and a tf
// listener (as rviz has) keeps finding the camera without TF_OLD_DATA warnings. The bag starts
// paused (replay_loop.test): the test resumes it once the nodelet and every subscription here
// are connected.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>

#include <mutex>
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

TEST(ReplayLoop, TimeGoingBackwardsRestartsTrackingCleanly) {
  ros::NodeHandle nh, pnh("~");
  const int frames_per_pass = pnh.param("frames_per_pass", 60);
  const double timeout_s = pnh.param("timeout_s", 70.0);
  const double rate = pnh.param("rate", 0.5);  // of the bag's playback
  std::mutex mutex;
  std::vector<std::pair<ros::Time, std::string>> statuses;  // stamp, tracking state
  int tf_old_data = 0;
  std::string tf_old_example;
  std::string jumps, stale;
  long diagnostics_received = 0;
  auto status_sub = nh.subscribe<ir_terrain::TerrainStatus>(
      kNs + "/status", 200, [&](const ir_terrain::TerrainStatusConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        statuses.emplace_back(m->header.stamp, m->tracking_state);
      });
  auto rosout_sub =
      nh.subscribe<rosgraph_msgs::Log>("/rosout", 500, [&](const rosgraph_msgs::LogConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        if (m->msg.find("TF_OLD_DATA") != std::string::npos) {
          ++tf_old_data;
          tf_old_example = m->name + ": " + m->msg;
        }
      });
  auto diagnostics_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        ++diagnostics_received;
        for (const auto& s : m->status) {
          for (const auto& kv : s.values) {
            if (kv.key == "time jumps back (tracking restarted)") jumps = kv.value;
            if (kv.key == "frames dropped (stale stamps)") stale = kv.value;
          }
        }
      });
  std::vector<ros::Time> inputs;  // image stamps as the bag plays them
  auto image_sub = nh.subscribe<sensor_msgs::Image>("/ir/image_raw", 200,
                                                    [&](const sensor_msgs::ImageConstPtr& m) {
                                                      std::lock_guard<std::mutex> lock(mutex);
                                                      inputs.push_back(m->header.stamp);
                                                    });
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer, nh);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(
      waitForNodelet(kManager, kNodelet, {kNs + "/status"}, {kNodelet + "/reload_model"}, 30.0));
  const std::string me = ros::this_node::getName();
  ASSERT_TRUE(waitFor(
      [&] {
        return connected("/player", "/ir/image_raw", kManager) &&
               connected("/player", "/ir/camera_info", kManager) &&
               connected("/player", "/ir/image_raw", me) &&
               connected(kManager, kNs + "/status", me) && connected(kManager, "/tf", me) &&
               connected(kManager, "/diagnostics", me);
      },
      30.0, "the player connected to the nodelet and to us, and the nodelet to us"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));

  // Wait for the first restart and a whole pass after it, with tf looked up as rviz would: once
  // the bag has started again, every 50 ms (a pacing of the lookups, as rviz's frame rate).
  int lookups = 0, failed_lookups = 0;
  size_t restart = 0;
  ros::WallTime last_lookup;
  EXPECT_TRUE(waitFor(
      [&] {
        {
          std::lock_guard<std::mutex> lock(mutex);
          for (size_t i = restart == 0 ? 1 : statuses.size(); i < statuses.size(); ++i) {
            if (statuses[i].first < statuses[i - 1].first) {
              restart = i;
              break;
            }
          }
          if (restart > 0 && statuses.size() >= restart + frames_per_pass + 1) return true;
        }
        if (restart > 0 && (ros::WallTime::now() - last_lookup).toSec() >= 0.05) {
          ++lookups;
          try {
            buffer.lookupTransform("odom", "ir_optical", ros::Time(0), ros::Duration(0.2));
          } catch (const tf2::TransformException&) {
            ++failed_lookups;
          }
          last_lookup = ros::WallTime::now();
        }
        return false;
      },
      timeout_s, "the bag played again and a whole pass answered after the restart"));
  // Two more diagnostics messages, the second sent after that pass: its counters include every
  // frame of it. The updater sends one a second of bag time, 1 / rate seconds of wall time.
  long diagnostics_at_end = 0;
  {
    std::lock_guard<std::mutex> lock(mutex);
    diagnostics_at_end = diagnostics_received;
  }
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return diagnostics_received >= diagnostics_at_end + 2;
      },
      10.0 + 2.0 / rate, "the diagnostics after the second pass"));
  spinner.stop();

  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GT(restart, 0u) << "the bag never started again (" << statuses.size() << " frames)";
  // Every frame the bag played is answered (a frame lost in transport on a loaded machine is
  // counted as a stamp gap in the diagnostics; allow two).
  EXPECT_GE(static_cast<int>(restart), frames_per_pass - 2) << "frames of the first pass";
  EXPECT_EQ(statuses[restart].second, "initializing") << "tracking did not restart at the jump";
  size_t end = restart + 1;
  while (end < statuses.size() && statuses[end - 1].first < statuses[end].first) ++end;
  EXPECT_GE(static_cast<int>(end - restart), frames_per_pass - 2) << "frames of the second pass";
  int tracking_second_pass = 0;
  for (size_t i = restart + 1; i < end; ++i)
    tracking_second_pass += statuses[i].second == "tracking";
  EXPECT_GE(tracking_second_pass, static_cast<int>(end - restart) - 3);
  int inputs_second_pass = 0;
  for (size_t i = 1; i < inputs.size(); ++i) {
    if (inputs[i] < inputs[i - 1]) {
      while (++i < inputs.size() && inputs[i - 1] < inputs[i]) ++inputs_second_pass;
      break;
    }
  }
  std::printf("replay loop: %zu frames answered in the first pass, %zu in the second (%d played)\n",
              restart, end - restart, inputs_second_pass + 1);
  EXPECT_GE(std::atoi(jumps.c_str()), 1) << "diagnostics: '" << jumps << "'";
  EXPECT_EQ(stale, "0") << "frames were dropped as stale";
  EXPECT_EQ(tf_old_data, 0) << tf_old_example;
  EXPECT_GT(lookups, 10);
  EXPECT_LE(failed_lookups, 2) << "of " << lookups << " tf lookups after the restart";
}

}  // namespace
