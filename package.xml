<?xml version="1.0"?>
<package format="3">
  <name>ir_terrain</name>
  <version>0.1.0</version>
  <description>
    Terrain segmentation of cross-country infrared images (grass and shrubs, trees, road) with
    upright SURF features, NN and MLP classifiers, feature tracking and camera pose prediction.
    A ROS-free core library, command-line tools, an IR drive simulator and a nodelet.
  </description>
  <maintainer email="ir-terrain@example.com">ir_terrain developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rviz</exec_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>image_transport</depend>
  <depend>rosbag</depend>
  <depend>cv_bridge</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>nav_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>message_filters</depend>
  <depend>std_srvs</depend>
  <depend>image_geometry</depend>
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <depend>zlib</depend>
  <build_depend>nlohmann-json-dev</build_depend>

  <test_depend>rostest</test_depend>
  <test_depend>robot_state_publisher</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
