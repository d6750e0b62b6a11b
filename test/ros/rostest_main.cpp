// main() of the gtest nodes that rostest runs: a ROS node (rostest names it after the test)
// around all the tests of the binary.
#include <gtest/gtest.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "ir_terrain_rostest");
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}
