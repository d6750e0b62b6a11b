// Standalone node: loads ir_terrain/TerrainNodelet in-process, for users who do not run a
// nodelet manager (remappings and private parameters pass through as for any node).
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "ir_terrain");
  nodelet::Loader loader;
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string my_argv;
  if (!loader.load(ros::this_node::getName(), "ir_terrain/TerrainNodelet", remappings, my_argv)) {
    ROS_FATAL("ir_terrain_node: could not load ir_terrain/TerrainNodelet");
    return 1;
  }
  ros::spin();
  return 0;
}
