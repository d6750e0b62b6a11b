// Where the camera sits on the rover, and the tracker's camera poses re-expressed as the odometry
// of the frame that carries it (REP-105, nav_msgs/Odometry's conventions).
//
// The tracker has an odom of its own ("tracker odom"): the first camera pose, level, looking
// along +x (initialOdomTCamera()). A rover's odom is its base frame's pose at the first frame,
// z up when it starts on level ground; the camera's tilt is in the mounting base_T_camera (the
// URDF's base_link -> optical frame). CameraMounting maps one into the other:
//
//   odom_T_child = odom_T_tracker * tracker_T_camera * camera_T_child
//
// with child the base frame (onBase: odom_T_tracker = base_T_camera * initialOdomTCamera()^-1,
// so the first base pose is the identity) or the camera itself (cameraOnly: the tracker's odom
// as it is, child = camera).
//
// The covariances follow nav_msgs/Odometry: the pose's [position; rotation] about the axes of
// odom (the parent frame), the rotation error as a small rotation vector applied on the left
// (R_true = Exp(dphi) R); the twist's [v; w] and their covariance in the child frame. The
// tracker's come as [position (tracker odom); rotation vector (camera frame, applied on the
// right)] and twist [v (tracker odom); w (camera frame)] (PoseFilter), and are propagated to
// first order. The position-rotation and velocity-rate cross terms this creates (a lever arm
// between camera and base) are kept.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ir_terrain::tracking {

struct TrackingFrame;

/// The odometry of the child frame, as nav_msgs/Odometry carries it.
struct ChildOdometry {
  Eigen::Isometry3d odom_T_child = Eigen::Isometry3d::Identity();
  /// [position; rotation vector], both about odom's axes.
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Identity();
  /// [v; w] of the child frame, in the child frame.
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> twist_covariance = Eigen::Matrix<double, 6, 6>::Identity();
};

class CameraMounting {
 public:
  /// The camera is the child: odom is the tracker's own (level camera at the origin).
  static CameraMounting cameraOnly();
  /// The camera is the child, odom the tracker's turned so that `tracker_up` (GroundLevel::up(),
  /// the ground's up direction in the tracker's odom) is its z: the camera's initial pitch and
  /// roll are those it has over the ground, its heading and position stay the tracker's.
  /// Throws InvalidParameter when `tracker_up` is zero or not finite.
  static CameraMounting cameraLevelled(const Eigen::Vector3d& tracker_up);
  /// The camera mounted on a base frame: `base_T_camera` maps camera points into the base.
  /// Throws InvalidParameter when its linear part is not a rotation or a value is not finite.
  static CameraMounting onBase(const Eigen::Isometry3d& base_T_camera);

  const Eigen::Isometry3d& childTCamera() const { return child_T_camera_; }
  const Eigen::Isometry3d& odomTTracker() const { return odom_T_tracker_; }

  Eigen::Isometry3d odomTCamera(const Eigen::Isometry3d& tracker_T_camera) const {
    return odom_T_tracker_ * tracker_T_camera;
  }
  Eigen::Isometry3d odomTChild(const Eigen::Isometry3d& tracker_T_camera) const {
    return odom_T_tracker_ * tracker_T_camera * camera_T_child_;
  }
  /// A point in the tracker's odom (e.g. TrackingFrame::points_odom) in odom.
  Eigen::Vector3d toOdom(const Eigen::Vector3d& tracker_point) const {
    return odom_T_tracker_ * tracker_point;
  }

  /// The child's odometry from the tracker's pose estimate `tracker_T_camera` with its
  /// covariance, twist and twist covariance (PoseFilter's conventions, see the file comment).
  ChildOdometry odometry(const Eigen::Isometry3d& tracker_T_camera,
                         const Eigen::Matrix<double, 6, 6>& pose_covariance,
                         const Eigen::Matrix<double, 6, 1>& twist,
                         const Eigen::Matrix<double, 6, 6>& twist_covariance) const;
  /// The same from a frame's estimate (odom_T_camera, covariance, twist, twist_covariance).
  ChildOdometry odometry(const TrackingFrame& frame) const;

 private:
  CameraMounting(const Eigen::Isometry3d& odom_T_tracker, const Eigen::Isometry3d& child_T_camera);
  Eigen::Isometry3d odom_T_tracker_;
  Eigen::Isometry3d child_T_camera_;
  Eigen::Isometry3d camera_T_child_;
};

}  // namespace ir_terrain::tracking
