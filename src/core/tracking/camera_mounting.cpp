#include "ir_terrain/tracking/camera_mounting.h"

#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/tracking/terrain_tracker.h"
#include "skew.h"

namespace ir_terrain::tracking {

using detail::skew;

CameraMounting::CameraMounting(const Eigen::Isometry3d& odom_T_tracker,
                               const Eigen::Isometry3d& child_T_camera)
    : odom_T_tracker_(odom_T_tracker),
      child_T_camera_(child_T_camera),
      camera_T_child_(child_T_camera.inverse()) {}

CameraMounting CameraMounting::cameraOnly() {
  return CameraMounting(Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity());
}

CameraMounting CameraMounting::cameraLevelled(const Eigen::Vector3d& tracker_up) {
  if (!tracker_up.allFinite() || !(tracker_up.norm() > 0)) {
    common::failParameter("CameraMounting.tracker_up", "zero or non-finite", "must be a direction");
  }
  // The smallest rotation that takes up to z: about the horizontal axis, so no heading is made
  // up.
  Eigen::Isometry3d odom_T_tracker = Eigen::Isometry3d::Identity();
  odom_T_tracker.linear() =
      Eigen::Quaterniond::FromTwoVectors(tracker_up, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return CameraMounting(odom_T_tracker, Eigen::Isometry3d::Identity());
}

CameraMounting CameraMounting::onBase(const Eigen::Isometry3d& base_T_camera) {
  const Eigen::Matrix3d R = base_T_camera.linear();
  if (!base_T_camera.matrix().allFinite()) {
    common::failParameter("CameraMounting.base_T_camera", "non-finite values",
                          "must be a finite rigid transform");
  }
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || R.determinant() < 0) {
    common::failParameter("CameraMounting.base_T_camera",
                          "|R^T R - I| = " + common::formatValue(orthogonality) +
                              ", det R = " + common::formatValue(R.determinant()),
                          "its linear part must be a rotation");
  }
  // The first camera pose in the tracker's odom is initialOdomTCamera(): in odom it must be
  // base_T_camera, so that the first base pose is the identity.
  return CameraMounting(base_T_camera * initialOdomTCamera().inverse(), base_T_camera);
}

ChildOdometry CameraMounting::odometry(const Eigen::Isometry3d& tracker_T_camera,
                                       const Eigen::Matrix<double, 6, 6>& pose_covariance,
                                       const Eigen::Matrix<double, 6, 1>& twist,
                                       const Eigen::Matrix<double, 6, 6>& twist_covariance) const {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  ChildOdometry out;
  out.odom_T_child = odomTChild(tracker_T_camera);
  const Eigen::Matrix3d R_A = odom_T_tracker_.linear();
  const Eigen::Matrix3d R_c = tracker_T_camera.linear();
  const Eigen::Matrix3d R_w = R_A * R_c;  // camera -> odom
  const Eigen::Matrix3d R_bc = child_T_camera_.linear();
  const Eigen::Vector3d t_cb = camera_T_child_.translation();  // the child's origin, camera frame

  // Pose: p_child = R_A (p_c + R_c t_cb) + t_A, R_child = R_A R_c R_cb. A camera-frame error
  // dtheta (R_c Exp(dtheta)) is the odom-axes error R_w dtheta; it moves the child's origin by
  // R_w (dtheta x t_cb) = -R_w [t_cb]x dtheta.
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = R_A;
  J.topRightCorner<3, 3>() = -R_w * skew(t_cb);
  J.bottomRightCorner<3, 3>() = R_w;
  out.pose_covariance = J * pose_covariance * J.transpose();

  // Twist in the child frame: v_child = R_bc (R_c^T v_c + w_c x t_cb), w_child = R_bc w_c.
  const Eigen::Vector3d v_c = twist.head<3>();
  const Eigen::Vector3d w_c = twist.tail<3>();
  out.twist.head<3>() = R_bc * (R_c.transpose() * v_c + w_c.cross(t_cb));
  out.twist.tail<3>() = R_bc * w_c;
  Matrix6d K = Matrix6d::Zero();
  K.topLeftCorner<3, 3>() = R_bc * R_c.transpose();
  K.topRightCorner<3, 3>() = -R_bc * skew(t_cb);
  K.bottomRightCorner<3, 3>() = R_bc;
  out.twist_covariance = K * twist_covariance * K.transpose();
  return out;
}

ChildOdometry CameraMounting::odometry(const TrackingFrame& frame) const {
  return odometry(frame.odom_T_camera, frame.covariance, frame.twist, frame.twist_covariance);
}

}  // namespace ir_terrain::tracking
