#include "ir_terrain/ros/drive_bag_writer.h"

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/ros/camera_info_conversion.h"
#include "ir_terrain/tracking/camera_mounting.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::ros_io {

DriveBagWriter::DriveBagWriter(const std::string& path, const common::CameraIntrinsics& intrinsics,
                               const Eigen::Isometry3d& base_T_camera, const DriveBagTopics& topics)
    : bag_(std::make_unique<rosbag::Bag>()),
      intrinsics_(intrinsics),
      base_T_camera_(base_T_camera),
      topics_(topics) {
  try {
    bag_->open(path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw common::FileFormatError(path + ": cannot write the bag (" + e.what() + ")");
  }
}

DriveBagWriter::~DriveBagWriter() {
  bag_->close();
}

void DriveBagWriter::write(const cv::Mat& image, const common::StampedPose& pose) {
  const ros::Time stamp(pose.stamp);
  std_msgs::Header header;
  header.seq = seq_++;
  header.stamp = stamp;
  header.frame_id = topics_.frame_id;
  const std::string encoding = image.depth() == CV_16U ? sensor_msgs::image_encodings::MONO16
                                                       : sensor_msgs::image_encodings::MONO8;
  const sensor_msgs::ImagePtr msg = cv_bridge::CvImage(header, encoding, image).toImageMsg();

  const sensor_msgs::CameraInfo info = cameraInfoOf(intrinsics_, header);

  const bool with_base = !topics_.base_frame.empty();
  auto transform = [&](const Eigen::Isometry3d& parent_T_child, const std::string& parent,
                       const std::string& child) {
    geometry_msgs::TransformStamped t = tf2::eigenToTransform(parent_T_child);
    t.header.stamp = stamp;
    t.header.frame_id = parent;
    t.child_frame_id = child;
    return t;
  };
  if (header.seq == 0) {
    // Latched, as robot_state_publisher's static transforms are: the mounting, and where the
    // nodelet's odom starts, so that rviz shows the estimated and the true rover in one tree.
    tf2_msgs::TFMessage static_msg;
    if (with_base) {
      static_msg.transforms.push_back(
          transform(base_T_camera_, topics_.base_frame, topics_.frame_id));
    }
    if (!topics_.odom_frame.empty()) {
      Eigen::Isometry3d world_T_odom;
      if (with_base) {
        world_T_odom = pose.world_T_camera * base_T_camera_.inverse();  // the base's first pose
      } else {
        // The first camera pose, levelled as the nodelet levels it from the ground (here from
        // the true up).
        const Eigen::Isometry3d world_T_tracker =
            pose.world_T_camera * tracking::initialOdomTCamera().inverse();
        const Eigen::Vector3d tracker_up =
            world_T_tracker.linear().transpose() * Eigen::Vector3d::UnitZ();
        world_T_odom =
            world_T_tracker *
            tracking::CameraMounting::cameraLevelled(tracker_up).odomTTracker().inverse();
      }
      static_msg.transforms.push_back(
          transform(world_T_odom, topics_.world_frame, topics_.odom_frame));
    }
    if (!static_msg.transforms.empty()) {
      // A connection header given to rosbag replaces the one it makes: it needs all the fields.
      auto latched = boost::make_shared<ros::M_string>();
      (*latched)["type"] = ros::message_traits::datatype(static_msg);
      (*latched)["md5sum"] = ros::message_traits::md5sum(static_msg);
      (*latched)["message_definition"] = ros::message_traits::definition(static_msg);
      (*latched)["latching"] = "1";
      (*latched)["callerid"] = "/ir_terrain_simulator";
      bag_->write("/tf_static", stamp, static_msg, latched);
    }
  }

  tf2_msgs::TFMessage tf_msg;
  tf_msg.transforms.push_back(
      transform(pose.world_T_camera, topics_.world_frame, topics_.ground_truth_frame));
  if (with_base) {
    tf_msg.transforms.push_back(transform(pose.world_T_camera * base_T_camera_.inverse(),
                                          topics_.world_frame, topics_.base_ground_truth_frame));
  }

  bag_->write(topics_.camera_ns + "/image_raw", stamp, *msg);
  bag_->write(topics_.camera_ns + "/camera_info", stamp, info);
  bag_->write("/tf", stamp, tf_msg);
}

}  // namespace ir_terrain::ros_io
