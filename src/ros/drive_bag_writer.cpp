#include "ir_terrain/ros/drive_bag_writer.h"

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::ros_io {

DriveBagWriter::DriveBagWriter(const std::string& path, const CameraIntrinsics& intrinsics,
                               const DriveBagTopics& topics)
    : bag_(std::make_unique<rosbag::Bag>()), intrinsics_(intrinsics), topics_(topics) {
  try {
    bag_->open(path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw FileFormatError(path + ": cannot write the bag (" + e.what() + ")");
  }
}

DriveBagWriter::~DriveBagWriter() { bag_->close(); }

void DriveBagWriter::write(const cv::Mat& image, const StampedPose& pose) {
  const ros::Time stamp(pose.stamp);
  std_msgs::Header header;
  header.seq = seq_++;
  header.stamp = stamp;
  header.frame_id = topics_.frame_id;
  const std::string encoding = image.depth() == CV_16U ? sensor_msgs::image_encodings::MONO16
                                                       : sensor_msgs::image_encodings::MONO8;
  const sensor_msgs::ImagePtr msg = cv_bridge::CvImage(header, encoding, image).toImageMsg();

  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = intrinsics_.width;
  info.height = intrinsics_.height;
  info.distortion_model = intrinsics_.distortion_model;
  info.D = intrinsics_.distortion;
  info.K = {intrinsics_.fx, 0, intrinsics_.cx, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {intrinsics_.fx, 0, intrinsics_.cx, 0, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 0, 1, 0};

  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = topics_.world_frame;
  tf.child_frame_id = topics_.ground_truth_frame;
  const Eigen::Vector3d t = pose.world_T_camera.translation();
  const Eigen::Quaterniond q(pose.world_T_camera.linear());
  tf.transform.translation.x = t.x();
  tf.transform.translation.y = t.y();
  tf.transform.translation.z = t.z();
  tf.transform.rotation.x = q.x();
  tf.transform.rotation.y = q.y();
  tf.transform.rotation.z = q.z();
  tf.transform.rotation.w = q.w();
  tf2_msgs::TFMessage tf_msg;
  tf_msg.transforms.push_back(tf);

  bag_->write(topics_.camera_ns + "/image_raw", stamp, *msg);
  bag_->write(topics_.camera_ns + "/camera_info", stamp, info);
  bag_->write("/tf", stamp, tf_msg);
}

}  // namespace ir_terrain::ros_io
