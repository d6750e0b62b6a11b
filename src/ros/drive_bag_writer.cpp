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
                               const DriveBagTopics& topics)
    : bag_(std::make_unique<rosbag::Bag>()), intrinsics_(intrinsics), topics_(topics) {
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

  if (header.seq == 0 && !topics_.odom_frame.empty()) {
    // Where the nodelet's odom starts: the first camera pose, levelled as the nodelet levels it
    // from the ground (here from the true up), latched as a camera driver's static transforms
    // are, so that rviz shows the estimated and the true camera in one tree.
    const Eigen::Isometry3d world_T_tracker =
        pose.world_T_camera * tracking::initialOdomTCamera().inverse();
    const Eigen::Vector3d tracker_up =
        world_T_tracker.linear().transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Isometry3d world_T_odom =
        world_T_tracker *
        tracking::CameraMounting::cameraLevelled(tracker_up).odomTTracker().inverse();
    geometry_msgs::TransformStamped odom = tf2::eigenToTransform(world_T_odom);
    odom.header.stamp = stamp;
    odom.header.frame_id = topics_.world_frame;
    odom.child_frame_id = topics_.odom_frame;
    tf2_msgs::TFMessage static_msg;
    static_msg.transforms.push_back(odom);
    // A connection header given to rosbag replaces the one it makes: it needs all the fields.
    auto latched = boost::make_shared<ros::M_string>();
    (*latched)["type"] = ros::message_traits::datatype(static_msg);
    (*latched)["md5sum"] = ros::message_traits::md5sum(static_msg);
    (*latched)["message_definition"] = ros::message_traits::definition(static_msg);
    (*latched)["latching"] = "1";
    (*latched)["callerid"] = "/ir_terrain_simulator";
    bag_->write("/tf_static", stamp, static_msg, latched);
  }

  geometry_msgs::TransformStamped tf = tf2::eigenToTransform(pose.world_T_camera);
  tf.header.stamp = stamp;
  tf.header.frame_id = topics_.world_frame;
  tf.child_frame_id = topics_.ground_truth_frame;
  tf2_msgs::TFMessage tf_msg;
  tf_msg.transforms.push_back(tf);

  bag_->write(topics_.camera_ns + "/image_raw", stamp, *msg);
  bag_->write(topics_.camera_ns + "/camera_info", stamp, info);
  bag_->write("/tf", stamp, tf_msg);
}

}  // namespace ir_terrain::ros_io
