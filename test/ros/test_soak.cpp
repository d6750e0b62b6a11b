// Soak test of the terrain nodelet (soak.test): counts the frames the bag plays, the statuses
// the nodelet answers and the drops its diagnostics count; samples the manager's resident
// memory after warm-up; checks every pose on /odometry is finite. The bag starts paused
// (soak.test): the test resumes it once the nodelet and every subscription here are connected.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/SetBool.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include <set>
#include <vector>
#include "node_process.h"
#include "wait_for.h"

#include "ir_terrain/TerrainStatus.h"

namespace {

using ir_terrain::test::connected;
using ir_terrain::test::pidOfNode;
using ir_terrain::test::residentMb;
using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

TEST(Soak, EveryFrameAnsweredOrCounted) {
  ros::NodeHandle nh, pnh("~");
  const long frames = pnh.param("frames", 5000);
  const double input_rate_hz = pnh.param("input_rate_hz", 60.0);
  const double max_growth_mb = pnh.param("max_rss_growth_mb", 40.0);  // <= 0: not checked
  const long warm_up = std::min(1000L, frames / 10);  // answers before memory is sampled
  const std::string manager = pnh.param<std::string>("manager_name", "soak_manager");
  const int pid = pidOfNode(manager);
  ASSERT_GT(pid, 0) << "no nodelet manager process";

  std::mutex mutex;
  long inputs = 0, answered = 0, non_finite = 0, jumps_seen = 0, inputs_at_pause = 0;
  ros::Time last_input;
  std::vector<ros::Time> played;                // input stamps in the order the bag played them
  std::vector<ros::Time> answered_order;        // status stamps in the order they were answered
  std::map<std::string, std::string> pipeline;  // last diagnostics of the pipeline
  // After the pause: the pipeline diagnostics received since, and the counters of the last two.
  bool pausing = false;
  long diagnostics_after_pause = 0;
  std::string counters_before_last, counters_last;
  auto image_sub = nh.subscribe<sensor_msgs::Image>(
      "/ir/image_raw", 2000, [&](const sensor_msgs::ImageConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        ++inputs;
        played.push_back(m->header.stamp);
        if (!last_input.isZero() && m->header.stamp < last_input) ++jumps_seen;
        last_input = m->header.stamp;
      });
  auto status_sub = nh.subscribe<ir_terrain::TerrainStatus>(
      "/status", 2000, [&](const ir_terrain::TerrainStatusConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        ++answered;
        answered_order.push_back(m->header.stamp);
      });
  auto odometry_sub =
      nh.subscribe<nav_msgs::Odometry>("/odometry", 2000, [&](const nav_msgs::OdometryConstPtr& m) {
        const auto& p = m->pose.pose;
        const bool finite = std::isfinite(p.position.x) && std::isfinite(p.position.y) &&
                            std::isfinite(p.position.z) && std::isfinite(p.orientation.w) &&
                            std::isfinite(p.orientation.x) && std::isfinite(p.orientation.y) &&
                            std::isfinite(p.orientation.z);
        std::lock_guard<std::mutex> lock(mutex);
        non_finite += !finite;
      });
  auto diagnostics_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 100, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& s : m->status) {
          if (s.name.find("pipeline") == std::string::npos) continue;
          for (const auto& kv : s.values) pipeline[kv.key] = kv.value;
          if (pausing) {
            ++diagnostics_after_pause;
            counters_before_last = counters_last;
            counters_last = pipeline["frames processed"] + " " +
                            pipeline["frames skipped (bad input)"] + " " +
                            pipeline["frames missing (stamp gaps)"] + " " +
                            pipeline["frames dropped (stale stamps)"];
          }
        }
      });
  ros::AsyncSpinner spinner(3);
  spinner.start();
  ASSERT_TRUE(waitForNodelet("/" + manager, "/terrain", {"/status", "/odometry"},
                             {"/terrain/reload_model"}, 30.0));
  const std::string me = ros::this_node::getName();
  ASSERT_TRUE(waitFor(
      [&] {
        return connected("/player", "/ir/image_raw", "/" + manager) &&
               connected("/player", "/ir/camera_info", "/" + manager) &&
               connected("/player", "/ir/image_raw", me) && status_sub.getNumPublishers() > 0 &&
               odometry_sub.getNumPublishers() > 0 && diagnostics_sub.getNumPublishers() > 0;
      },
      30.0, "the player connected to the nodelet and to us, and the nodelet to us"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));

  // Resident memory: the median of the samples just after warm-up against the median of the
  // last ones (a leak grows; a queue filling for a moment does not).
  std::vector<double> rss_samples;
  double rss_max = 0;
  const ros::WallTime start = ros::WallTime::now();
  const ros::WallTime deadline = start + ros::WallDuration(frames / input_rate_hz * 1.5 + 60);
  ros::WallTime last_report = start;
  while (ros::WallTime::now() < deadline) {
    long seen;
    {
      std::lock_guard<std::mutex> lock(mutex);
      seen = answered;
      if (inputs >= frames) break;
    }
    const double rss = residentMb(pid);
    if (seen >= warm_up) {
      rss_samples.push_back(rss);
      rss_max = std::max(rss_max, rss);
    }
    if ((ros::WallTime::now() - last_report).toSec() > 20) {
      std::printf("soak: %ld frames answered, %.1f MB resident\n", seen, rss);
      std::fflush(stdout);
      last_report = ros::WallTime::now();
    }
    // The sampling period of the resident memory (not a wait: the loop ends when the bag has
    // played the frames, or at the deadline).
    ros::WallDuration(0.5).sleep();
  }
  // Pause the bag, so that every frame played has been answered or dropped when counting.
  {
    std::lock_guard<std::mutex> lock(mutex);
    pausing = true;
  }
  std_srvs::SetBool pause;
  pause.request.data = true;
  const bool paused = ros::service::call("/player/pause_playback", pause);
  {
    std::lock_guard<std::mutex> lock(mutex);
    inputs_at_pause = inputs;
  }
  // The last answers: the nodelet has settled when two diagnostics after the pause show the same
  // counters (nothing processed or dropped between them, about a second) and we have the status
  // of every frame it processed.
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return diagnostics_after_pause >= 2 && counters_last == counters_before_last &&
               pipeline.count("frames processed") &&
               std::stol(pipeline.at("frames processed")) == answered;
      },
      30.0,
      "the nodelet settled after the pause (the same counters in two diagnostics, each "
      "processed frame's status here)"));
  spinner.stop();

  std::lock_guard<std::mutex> lock(mutex);
  auto median = [](std::vector<double> v) {
    if (v.empty()) return -1.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const size_t n = std::min<size_t>(10, rss_samples.size() / 2);
  const double rss_after_warmup =
      median(std::vector<double>(rss_samples.begin(), rss_samples.begin() + n));
  const double rss_at_end = median(std::vector<double>(rss_samples.end() - n, rss_samples.end()));
  const double seconds = (ros::WallTime::now() - start).toSec();
  auto count = [&](const std::string& key) {
    return pipeline.count(key) ? std::stol(pipeline.at(key)) : -1L;
  };
  const long gaps = count("frames missing (stamp gaps)"),
             stale = count("frames dropped (stale stamps)"),
             skipped = count("frames skipped (bad input)"),
             jumps = count("time jumps back (tracking restarted)");
  // Frames lost next to a jump back (before the first or after the last answered frame of a
  // pass of the bag) leave no stamp gap for the nodelet to count; the test sees them here. One
  // per jump is lost before the nodelet: the first image of a pass often reaches
  // image_transport's camera synchronizer (message_filters' ExactTime) before the last
  // camera_info of the pass before; pairing that one clears every unpaired message stamped
  // earlier, the new first image too (measured: stamp 0.000 of every pass but the first). The
  // looping bag plays the same stamps in every pass, so answers are matched to the played
  // frames pass by pass (a pass ends where the stamps go back, in both sequences).
  auto passes = [](const std::vector<ros::Time>& stamps) {
    std::vector<std::set<ros::Time>> out;
    for (size_t i = 0; i < stamps.size(); ++i) {
      if (i == 0 || !(stamps[i - 1] < stamps[i])) out.emplace_back();
      out.back().insert(stamps[i]);
    }
    return out;
  };
  const std::vector<std::set<ros::Time>> played_passes = passes(played);
  const std::vector<std::set<ros::Time>> answered_passes = passes(answered_order);
  long lost_at_pass_edges = 0;
  for (size_t k = 0; k < played_passes.size(); ++k) {
    const std::set<ros::Time> none;
    const std::set<ros::Time>& answers = k < answered_passes.size() ? answered_passes[k] : none;
    for (const ros::Time& stamp : played_passes[k]) {
      lost_at_pass_edges +=
          answers.empty() || stamp < *answers.begin() || *answers.rbegin() < stamp;
    }
  }
  const long unaccounted = inputs - (answered + gaps + stale + skipped + lost_at_pass_edges);
  std::printf(
      "soak: %ld frames played in %.0f s, %ld answered; diagnostics: %ld missing (stamp gaps), "
      "%ld stale, %ld skipped, %ld time jumps (%ld seen); %ld lost next to jumps back; %ld "
      "unaccounted; "
      "resident memory %.1f MB after warm-up, %.1f MB at the end, %.1f MB at most; diagnostics "
      "say %ld processed\n",
      inputs, seconds, answered, gaps, stale, skipped, jumps, jumps_seen, lost_at_pass_edges,
      unaccounted, rss_after_warmup, rss_at_end, rss_max, count("frames processed"));
  RecordProperty("answered", std::to_string(answered));
  RecordProperty("rss_growth_mb", std::to_string(rss_at_end - rss_after_warmup));
  ASSERT_TRUE(paused) << "rosbag play did not pause";
  // (the pause is a service call: a quarter of a second's frames may still come)
  EXPECT_LE(inputs - inputs_at_pause, std::lround(input_rate_hz / 4) + 1)
      << "frames still played after the pause";
  ASSERT_GE(inputs, frames) << "the bag did not play " << frames << " frames in time";
  ASSERT_GE(gaps, 0) << "no pipeline diagnostics";
  // The last pass may have been paused before any of its frames was answered (its first one is
  // the frame lost at a jump); every other pass has answers.
  ASSERT_GE(answered_passes.size() + 1, played_passes.size()) << "passes of the bag answered";
  // Every frame answered, or counted: as a stamp gap, stale or skipped (or lost next to a
  // jump back, where no stamp shows the gap).
  RecordProperty("unaccounted", std::to_string(unaccounted));
  EXPECT_EQ(unaccounted, 0) << "frames neither answered nor counted as dropped";
  EXPECT_LE(answered, inputs);
  EXPECT_GE(answered, inputs / 2) << "most frames should be answered at " << input_rate_hz << " Hz";
  // Every jump between answered frames counted (the test saw jumps_seen played).
  EXPECT_EQ(jumps, static_cast<long>(answered_passes.size()) - 1) << "time jumps back counted";
  EXPECT_EQ(skipped, 0);
  EXPECT_EQ(non_finite, 0) << "non-finite poses";
  if (max_growth_mb > 0) {
    ASSERT_GT(rss_after_warmup, 0);
    EXPECT_LT(rss_at_end - rss_after_warmup, max_growth_mb) << "resident memory grew";
  }
}

}  // namespace
