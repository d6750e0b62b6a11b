#include "ir_terrain/ros/terrain_messages.h"

#include <cstdint>

#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_eigen/tf2_eigen.h>

#include "ir_terrain/features/surf_scale.h"

namespace ir_terrain::ros_io {

ir_terrain::TerrainFeatures toFeaturesMessage(const std_msgs::Header& header,
                                              const pipeline::FrameResult& frame,
                                              const common::ClassSet& classes) {
  const tracking::TrackingFrame& t = frame.tracking;
  ir_terrain::TerrainFeatures msg;
  msg.header = header;
  msg.class_names = classes.names();
  msg.features.resize(frame.keypoints.size());
  for (size_t i = 0; i < frame.keypoints.size(); ++i) {
    const cv::KeyPoint& k = frame.keypoints[i];
    ir_terrain::TerrainFeature& f = msg.features[i];
    f.x = k.pt.x;
    f.y = k.pt.y;
    f.scale = features::surfScaleOfFilterSize(k.size);
    f.response = k.response;
    f.laplacian_sign = static_cast<std::int8_t>(k.class_id);
    if (static_cast<int>(i) < frame.memberships.rows) {
      const float* m = frame.memberships.ptr<float>(static_cast<int>(i));
      f.membership.assign(m, m + frame.memberships.cols);
    }
    f.track_id = i < t.track_id.size() ? t.track_id[i] : -1;
    f.age = i < t.age.size() ? t.age[i] : 0;
  }
  return msg;
}

ir_terrain::TerrainStatus toStatusMessage(const std_msgs::Header& header,
                                          const pipeline::FrameResult& frame) {
  const tracking::TrackingFrame& t = frame.tracking;
  ir_terrain::TerrainStatus status;
  status.header = header;
  status.features = static_cast<std::uint32_t>(frame.keypoints.size());
  status.tracked = static_cast<std::uint32_t>(t.tracked);
  status.classified = static_cast<std::uint32_t>(frame.classified);
  status.inliers = static_cast<std::uint32_t>(t.inliers);
  status.tracking_state = tracking::toString(t.state);
  status.failure = t.failure;
  const pipeline::StageTimes& times = frame.times;
  status.gain_ms = times.gain_ms;
  status.features_ms = times.features_ms;
  status.match_ms = times.match_ms;
  status.classify_ms = times.classify_ms;
  status.segment_ms = times.segment_ms;
  status.pose_ms = times.pose_ms;
  status.total_ms = times.total();
  return status;
}

nav_msgs::Odometry toOdometryMessage(const ros::Time& stamp, const std::string& odom_frame,
                                     const std::string& child, const tracking::ChildOdometry& o) {
  nav_msgs::Odometry odom;
  odom.header.stamp = stamp;
  odom.header.frame_id = odom_frame;
  odom.child_frame_id = child;
  odom.pose.pose = tf2::toMsg(o.odom_T_child);
  odom.twist.twist.linear.x = o.twist(0);
  odom.twist.twist.linear.y = o.twist(1);
  odom.twist.twist.linear.z = o.twist(2);
  odom.twist.twist.angular.x = o.twist(3);
  odom.twist.twist.angular.y = o.twist(4);
  odom.twist.twist.angular.z = o.twist(5);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      odom.pose.covariance[6 * r + c] = o.pose_covariance(r, c);
      odom.twist.covariance[6 * r + c] = o.twist_covariance(r, c);
    }
  }
  return odom;
}

sensor_msgs::PointCloud2 toPointCloudMessage(const ros::Time& stamp, const std::string& frame,
                                             const std::vector<Eigen::Vector3d>& points) {
  sensor_msgs::PointCloud2 cloud;
  cloud.header.stamp = stamp;
  cloud.header.frame_id = frame;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(points.size());
  // The iterators take the address of the first point: undefined on a cloud without points.
  if (!points.empty()) {
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    for (const Eigen::Vector3d& p : points) {
      *x = static_cast<float>(p.x());
      *y = static_cast<float>(p.y());
      *z = static_cast<float>(p.z());
      ++x, ++y, ++z;
    }
  }
  return cloud;
}

}  // namespace ir_terrain::ros_io
