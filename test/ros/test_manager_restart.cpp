// manager_restart.test: kills the nodelet manager (SIGKILL) while frames flow, and checks that
// after roslaunch respawned it the nodelet answers the frames again.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include <csignal>
#include <mutex>

#include "node_process.h"

namespace {

using ir_terrain::test::pidOfNode;

TEST(ManagerRestart, LabelsComeBackAfterTheManagerIsKilled) {
  ros::NodeHandle nh, pnh("~");
  const std::string manager = pnh.param<std::string>("manager_name", "restart_manager");
  const double window_s = pnh.param("window_s", 3.0);  // answers counted after the recovery
  std::mutex mutex;
  long labels = 0, inputs = 0;
  auto labels_sub =
      nh.subscribe<sensor_msgs::Image>("/labels", 100, [&](const sensor_msgs::ImageConstPtr&) {
        std::lock_guard<std::mutex> lock(mutex);
        ++labels;
      });
  auto image_sub = nh.subscribe<sensor_msgs::Image>("/ir/image_raw", 100,
                                                    [&](const sensor_msgs::ImageConstPtr&) {
                                                      std::lock_guard<std::mutex> lock(mutex);
                                                      ++inputs;
                                                    });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  auto count = [&](long* l, long* i) {
    std::lock_guard<std::mutex> lock(mutex);
    *l = labels;
    *i = inputs;
  };
  auto waitForLabels = [&](long at_least, double seconds) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(seconds);
    long l = 0, i = 0;
    while (ros::WallTime::now() < deadline) {
      count(&l, &i);
      if (l >= at_least) return true;
      ros::WallDuration(0.05).sleep();
    }
    return false;
  };
  ASSERT_TRUE(waitForLabels(30, 40.0)) << "no labels before the fault";

  const int pid = pidOfNode(manager);
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  // Respawned: a new manager process, and labels again.
  const ros::WallTime killed = ros::WallTime::now();
  int new_pid = -1;
  while ((new_pid = pidOfNode(manager)) <= 0 || new_pid == pid) {
    ASSERT_LT((ros::WallTime::now() - killed).toSec(), 30.0) << "the manager was not respawned";
    ros::WallDuration(0.1).sleep();
  }
  // Counted only now: labels the killed manager had already sent were still arriving just after
  // the kill and passed for a recovery (the new manager has no nodelet before the loader's
  // respawn). roslaunch waits respawn_delay (1 s) before starting the manager again, so by now
  // they have all been counted.
  long before = 0, inputs_at_respawn = 0;
  count(&before, &inputs_at_respawn);
  ASSERT_TRUE(waitForLabels(before + 1, 40.0)) << "no labels after the manager came back";
  const double recovery = (ros::WallTime::now() - killed).toSec();
  // And it keeps answering: over the next window_s, (nearly) every frame.
  long l0 = 0, i0 = 0, l1 = 0, i1 = 0;
  count(&l0, &i0);
  ros::WallDuration(window_s).sleep();
  count(&l1, &i1);
  std::printf(
      "manager restart: labels again %.1f s after the kill; then %ld of %ld frames answered\n",
      recovery, l1 - l0, i1 - i0);
  EXPECT_GE(l1 - l0, (i1 - i0) * 9 / 10);
  spinner.stop();
}

}  // namespace
