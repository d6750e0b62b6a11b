// The nodelet's messages from a processed frame, without a master: every feature with its
// membership per class of the model (four here), the status's counts and state, odometry's
// covariances row-major as nav_msgs defines them, and point clouds with and without points.
#include <gtest/gtest.h>

#include <sensor_msgs/point_cloud2_iterator.h>

#include <vector>

#include "ir_terrain/ros/terrain_messages.h"

namespace ir_terrain::ros_io {
namespace {

common::ClassSet fourMessageClasses() {
  std::vector<common::TerrainClassInfo> classes = common::ClassSet::method().classes();
  classes.push_back({"water", common::paletteColor(4), true});
  return common::ClassSet(classes);
}

TEST(TerrainMessages, FeaturesCarryTheModelsClassesAndEachMembership) {
  pipeline::FrameResult frame;
  frame.keypoints = {cv::KeyPoint(10.5f, 20.25f, 27.0f, -1, 0.01f, 0, 1),
                     cv::KeyPoint(100.f, 50.f, 51.0f, -1, 0.02f, 1, -1)};
  frame.memberships = (cv::Mat_<float>(2, 4) << 0.1f, 0.2f, 0.3f, 0.4f, 0.9f, 0.0f, 0.05f, 0.05f);
  frame.tracking.track_id = {7, -1};
  frame.tracking.age = {3, 0};
  std_msgs::Header header;
  header.stamp = ros::Time(12.5);
  header.frame_id = "ir_optical";
  const ir_terrain::TerrainFeatures msg = toFeaturesMessage(header, frame, fourMessageClasses());
  EXPECT_EQ(msg.header.stamp, header.stamp);
  EXPECT_EQ(msg.header.frame_id, "ir_optical");
  EXPECT_EQ(msg.class_names, (std::vector<std::string>{"grass", "trees", "road", "water"}));
  ASSERT_EQ(msg.features.size(), 2u);
  EXPECT_FLOAT_EQ(msg.features[0].x, 10.5f);
  EXPECT_FLOAT_EQ(msg.features[0].y, 20.25f);
  EXPECT_FLOAT_EQ(msg.features[0].scale, 1.2f * 27.0f / 9.0f) << "s = 1.2 L / 9";
  EXPECT_EQ(msg.features[0].laplacian_sign, 1);
  EXPECT_EQ(msg.features[1].laplacian_sign, -1);
  EXPECT_EQ(msg.features[0].membership, (std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f}));
  EXPECT_EQ(msg.features[1].membership, (std::vector<float>{0.9f, 0.0f, 0.05f, 0.05f}));
  EXPECT_EQ(msg.features[0].track_id, 7);
  EXPECT_EQ(msg.features[0].age, 3);
  EXPECT_EQ(msg.features[1].track_id, -1);
}

TEST(TerrainMessages, StatusCountsAndState) {
  pipeline::FrameResult frame;
  frame.keypoints.resize(5);
  frame.classified = 2;
  frame.tracking.tracked = 3;
  frame.tracking.inliers = 3;
  frame.tracking.state = tracking::TrackingState::kCoasting;
  frame.tracking.failure = "too few inliers";
  frame.times.features_ms = 2.5;
  frame.times.segment_ms = 1.0;
  const ir_terrain::TerrainStatus status = toStatusMessage(std_msgs::Header(), frame);
  EXPECT_EQ(status.features, 5u);
  EXPECT_EQ(status.tracked, 3u);
  EXPECT_EQ(status.classified, 2u);
  EXPECT_EQ(status.inliers, 3u);
  EXPECT_EQ(status.tracking_state, "coasting");
  EXPECT_EQ(status.failure, "too few inliers");
  EXPECT_FLOAT_EQ(status.features_ms, 2.5f);
  EXPECT_FLOAT_EQ(status.total_ms, static_cast<float>(frame.times.total()));
}

TEST(TerrainMessages, OdometryCovariancesAreRowMajor) {
  tracking::ChildOdometry o;
  o.odom_T_child.translation() = Eigen::Vector3d(1, 2, 3);
  o.twist << 0.5, 0, 0, 0, 0, 0.1;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      o.pose_covariance(r, c) = 10 * r + c;
      o.twist_covariance(r, c) = 100 + 10 * r + c;
    }
  }
  const nav_msgs::Odometry odom = toOdometryMessage(ros::Time(3.0), "odom", "base_link", o);
  EXPECT_EQ(odom.header.frame_id, "odom");
  EXPECT_EQ(odom.child_frame_id, "base_link");
  EXPECT_EQ(odom.pose.pose.position.z, 3.0);
  EXPECT_EQ(odom.pose.pose.orientation.w, 1.0);
  EXPECT_EQ(odom.twist.twist.linear.x, 0.5);
  EXPECT_EQ(odom.twist.twist.angular.z, 0.1);
  EXPECT_EQ(odom.pose.covariance[6 * 1 + 4], 14.0) << "row 1 (y), column 4 (rotation about y)";
  EXPECT_EQ(odom.twist.covariance[6 * 5 + 0], 150.0);
}

TEST(TerrainMessages, PointCloudsWithAndWithoutPoints) {
  const sensor_msgs::PointCloud2 empty = toPointCloudMessage(ros::Time(1.0), "odom", {});
  EXPECT_EQ(empty.width * empty.height, 0u);
  EXPECT_EQ(empty.fields.size(), 3u);
  const sensor_msgs::PointCloud2 cloud =
      toPointCloudMessage(ros::Time(1.0), "odom", {{1, 2, 3}, {-4, 5.5, 6}});
  EXPECT_EQ(cloud.header.frame_id, "odom");
  ASSERT_EQ(cloud.width * cloud.height, 2u);
  sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  EXPECT_EQ(*x, 1.0f);
  EXPECT_EQ(*z, 3.0f);
  ++x, ++y, ++z;
  EXPECT_EQ(*x, -4.0f);
  EXPECT_EQ(*y, 5.5f);
}

}  // namespace
}  // namespace ir_terrain::ros_io
