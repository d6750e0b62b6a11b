// manager_restart.test: kills the nodelet manager (SIGKILL) while frames flow, and checks that
// after roslaunch respawned it (ir_terrain.launch's respawn) the nodelet answers the frames
// again. The bag starts paused
// (manager_restart.test): the test resumes it once the nodelet is up and connected.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include <csignal>
#include <mutex>

#include "node_process.h"
#include "wait_for.h"

namespace {

using ir_terrain::test::connected;
using ir_terrain::test::MessageCounter;
using ir_terrain::test::pidOfNode;
using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

TEST(ManagerRestart, LabelsComeBackAfterTheManagerIsKilled) {
  ros::NodeHandle nh, pnh("~");
  // ir_terrain.launch's names: the namespace, the manager's and the loader's node names in it.
  const std::string ns = pnh.param<std::string>("ns", "/ir/terrain");
  const std::string manager_name = pnh.param<std::string>("manager_name", "ir_terrain_manager");
  const std::string manager = ns + "/" + manager_name;
  const std::string loader = ns + "/" + pnh.param<std::string>("nodelet_name", "ir_terrain");
  const double window_s = pnh.param("window_s", 3.0);  // answers counted after the recovery
  std::mutex mutex;
  long labels = 0, inputs = 0;
  auto labels_sub =
      nh.subscribe<sensor_msgs::Image>(ns + "/labels", 100, [&](const sensor_msgs::ImageConstPtr&) {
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
    return waitFor(
        [&] {
          long l = 0, i = 0;
          count(&l, &i);
          return l >= at_least;
        },
        seconds, std::to_string(at_least) + " label images");
  };
  ASSERT_TRUE(waitForNodelet(manager, loader, {ns + "/labels"}, {loader + "/reload_model"}, 30.0));
  ASSERT_TRUE(waitFor(
      [&] {
        return connected("/player", "/ir/image_raw", manager) &&
               connected("/player", "/ir/camera_info", manager) &&
               connected("/player", "/ir/image_raw", ros::this_node::getName()) &&
               labels_sub.getNumPublishers() > 0;
      },
      30.0, "the player connected to the nodelet and to us, and the nodelet to us"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));
  ASSERT_TRUE(waitForLabels(30, 40.0)) << "no labels before the fault";
  // The loader notices the manager's death by their bond: it must have formed
  // before the kill. (A manager killed 2 s after the load, before the bond had formed, and
  // respawned 1 s later left the loader waiting forever, and no label came back: measured.)
  // Formed once each side has had a heartbeat (1 s) of the other: the two connected both ways,
  // and two more heartbeats of each seen here.
  const std::string bond = manager + "/bond";
  MessageCounter bonds(nh, bond);
  ASSERT_TRUE(waitFor(
      [&] {
        return connected(manager, bond, loader) && connected(loader, bond, manager) &&
               bonds.from(manager) > 0 && bonds.from(loader) > 0;
      },
      30.0, "the bond of the loader and the manager connected both ways (" + bond + ")"));
  const long manager_beats = bonds.from(manager), loader_beats = bonds.from(loader);
  ASSERT_TRUE(waitFor(
      [&] {
        return bonds.from(manager) >= manager_beats + 2 && bonds.from(loader) >= loader_beats + 2;
      },
      10.0, "two more heartbeats of each side on " + bond));

  const int pid = pidOfNode(manager);
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  // Respawned: a new manager process, and labels again.
  const ros::WallTime killed = ros::WallTime::now();
  int new_pid = -1;
  ASSERT_TRUE(waitFor(
      [&] {
        new_pid = pidOfNode(manager);
        return new_pid > 0 && new_pid != pid;
      },
      30.0, "a new process of " + manager))
      << "the manager was not respawned";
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
  // A measurement window (the share of frames answered over window_s), not a wait.
  ros::WallDuration(window_s).sleep();
  count(&l1, &i1);
  std::printf(
      "manager restart: labels again %.1f s after the kill; then %ld of %ld frames answered\n",
      recovery, l1 - l0, i1 - i0);
  EXPECT_GE(l1 - l0, (i1 - i0) * 9 / 10);
  spinner.stop();
}

}  // namespace
