#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/tracking/camera_mounting.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::tracking {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d rotation(double roll_deg, double pitch_deg, double yaw_deg) {
  const double d = M_PI / 180.0;
  return (Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A camera 1.4 m above the base and 0.8 m ahead of it, pitched 10 deg down and yawed 20 deg:
// the URDF's base_link -> optical frame (optical axes: z forward, x right, y down).
Eigen::Isometry3d tiltedMounting() {
  Eigen::Isometry3d base_T_level = Eigen::Isometry3d::Identity();
  base_T_level.linear() = rotation(0, 10, 20);
  base_T_level.translation() = Eigen::Vector3d(0.8, 0.1, 1.4);
  return base_T_level * initialOdomTCamera();
}

// A camera pose somewhere along a drive, in the tracker's odom.
Eigen::Isometry3d somePose() {
  Eigen::Isometry3d level = Eigen::Isometry3d::Identity();
  level.linear() = rotation(3, -5, 40);
  level.translation() = Eigen::Vector3d(12.0, -3.0, 0.4);
  return level * initialOdomTCamera();
}

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d exp3(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

// A covariance with every correlation present, as a filter's could be.
Matrix6d someCovariance(double position_sigma, double rotation_sigma) {
  Matrix6d L = Matrix6d::Zero();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < r; ++c) L(r, c) = u(rng);
    L(r, r) = 1.0;
  }
  Eigen::Matrix<double, 6, 1> scale;
  scale << position_sigma, position_sigma, position_sigma, rotation_sigma, rotation_sigma,
      rotation_sigma;
  return scale.asDiagonal() * (L * L.transpose()) * scale.asDiagonal();
}

TEST(CameraMounting, TheFirstFramePutsTheBaseAtTheOriginAndTheCameraAtItsMounting) {
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  const Eigen::Isometry3d first = initialOdomTCamera();  // the tracker's first camera pose
  EXPECT_TRUE(mounting.odomTChild(first).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  EXPECT_TRUE(mounting.odomTCamera(first).isApprox(tiltedMounting(), 1e-12));
  // A point 10 m in front of the first camera is 10 m along the camera's axis from its mounting.
  const Eigen::Vector3d ahead = first * Eigen::Vector3d(0, 0, 10);
  EXPECT_TRUE(mounting.toOdom(ahead).isApprox(tiltedMounting() * Eigen::Vector3d(0, 0, 10), 1e-12));
}

TEST(CameraMounting, ARelativeMotionOfTheCameraIsTheSameMotionOfTheBase) {
  // The camera moves 2 m along its optical axis and turns 15 deg about its y (down) axis.
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.linear() = exp3(Eigen::Vector3d(0, 15 * M_PI / 180, 0));
  step.translation() = Eigen::Vector3d(0, 0, 2);
  const Eigen::Isometry3d before = somePose(), after = somePose() * step;
  const Eigen::Isometry3d base_step =
      mounting.odomTChild(before).inverse() * mounting.odomTChild(after);
  const Eigen::Isometry3d expected = tiltedMounting() * step * tiltedMounting().inverse();
  EXPECT_TRUE(base_step.isApprox(expected, 1e-9));
}

TEST(CameraMounting, CameraOnlyKeepsThePoseAndGivesTheRotationErrorAboutOdomsAxes) {
  const CameraMounting camera = CameraMounting::cameraOnly();
  const Eigen::Isometry3d pose = initialOdomTCamera();  // level, looking along odom's +x
  EXPECT_TRUE(camera.odomTChild(pose).isApprox(pose, 1e-12));
  // Uncertain only about the camera's optical axis (its z): in odom that is the x axis.
  Matrix6d cov = Matrix6d::Identity() * 1e-8;
  cov(5, 5) = 1e-2;
  const ChildOdometry odometry = camera.odometry(pose, cov, Vector6d::Zero(), Matrix6d::Identity());
  EXPECT_NEAR(odometry.pose_covariance(3, 3), 1e-2, 1e-9) << odometry.pose_covariance;
  EXPECT_NEAR(odometry.pose_covariance(5, 5), 1e-8, 1e-9) << odometry.pose_covariance;
}

// The propagated covariance against the spread of the child's pose when the camera's pose is
// drawn from the tracker's error distribution (first order: small errors).
TEST(CameraMounting, ThePoseCovarianceIsTheSpreadOfTheChildsPose) {
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  const Eigen::Isometry3d pose = somePose();
  const Matrix6d cov = someCovariance(0.03, 0.01);
  const ChildOdometry odometry = mounting.odometry(pose, cov, Vector6d::Zero(), cov);
  const Eigen::Isometry3d child = odometry.odom_T_child;
  const Eigen::Matrix<double, 6, 6> L = cov.llt().matrixL();
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d spread = Matrix6d::Zero();
  const int samples = 20000;
  for (int i = 0; i < samples; ++i) {
    Vector6d z;
    for (int k = 0; k < 6; ++k) z(k) = n(rng);
    const Vector6d e = L * z;  // [dp (tracker odom); dtheta (camera frame)]
    Eigen::Isometry3d drawn = pose;
    drawn.translation() += e.head<3>();
    drawn.linear() = pose.linear() * exp3(e.tail<3>());
    const Eigen::Isometry3d c = mounting.odomTChild(drawn);
    Vector6d d;
    d.head<3>() = c.translation() - child.translation();
    d.tail<3>() = rotationVector(c.linear() * child.linear().transpose());  // about odom's axes
    spread += d * d.transpose();
  }
  spread /= samples;
  // Sampling error ~ sqrt(2 / 20000) = 1 % of each variance; first-order terms are below that.
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      const double tolerance =
          0.04 * std::sqrt(odometry.pose_covariance(r, r) * odometry.pose_covariance(c, c));
      EXPECT_NEAR(odometry.pose_covariance(r, c), spread(r, c), tolerance) << r << ", " << c;
    }
  }
}

TEST(CameraMounting, TheTwistIsTheMotionOfTheChildFrameInItsOwnAxes) {
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  const Eigen::Isometry3d pose = somePose();
  Vector6d twist;  // v of the camera in the tracker's odom, w in the camera frame
  twist << 1.5, -0.4, 0.1, 0.05, -0.3, 0.02;
  const ChildOdometry odometry =
      mounting.odometry(pose, Matrix6d::Identity(), twist, Matrix6d::Identity());
  // The camera a moment later under that twist, and the child's motion between the two.
  const double dt = 1e-6;
  Eigen::Isometry3d later = pose;
  later.translation() += twist.head<3>() * dt;
  later.linear() = pose.linear() * exp3(twist.tail<3>() * dt);
  const Eigen::Isometry3d a = mounting.odomTChild(pose), b = mounting.odomTChild(later);
  const Eigen::Vector3d v = a.linear().transpose() * (b.translation() - a.translation()) / dt;
  const Eigen::Vector3d w = rotationVector(a.linear().transpose() * b.linear()) / dt;
  EXPECT_TRUE(odometry.twist.head<3>().isApprox(v, 1e-5)) << odometry.twist.transpose() << "\n"
                                                          << v.transpose();
  EXPECT_TRUE(odometry.twist.tail<3>().isApprox(w, 1e-5)) << w.transpose();
}

TEST(CameraMounting, TheTwistCovarianceFollowsTheTwistsJacobian) {
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  const Eigen::Isometry3d pose = somePose();
  const Matrix6d cov = someCovariance(0.2, 0.05);
  Vector6d twist;
  twist << 1.0, 0.2, 0.0, 0.0, 0.1, 0.0;
  const ChildOdometry odometry = mounting.odometry(pose, Matrix6d::Identity(), twist, cov);
  // The twist is linear in the camera's twist: its Jacobian by differences.
  Matrix6d K;
  for (int k = 0; k < 6; ++k) {
    Vector6d moved = twist;
    moved(k) += 1.0;
    K.col(k) = mounting.odometry(pose, Matrix6d::Identity(), moved, cov).twist - odometry.twist;
  }
  EXPECT_TRUE(odometry.twist_covariance.isApprox(K * cov * K.transpose(), 1e-9));
}

TEST(CameraMounting, RefusesAMountingThatIsNotARigidTransform) {
  Eigen::Isometry3d scaled = tiltedMounting();
  scaled.linear() *= 1.01;
  try {
    CameraMounting::onBase(scaled);
    FAIL() << "a scaled mounting was taken";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("base_T_camera"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rotation"), std::string::npos) << e.what();
  }
  Eigen::Isometry3d nan = tiltedMounting();
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(CameraMounting::onBase(nan), common::InvalidParameter);
}

// The tracker's frames carry what odometry() needs: a twist covariance from the filters.
TEST(CameraMounting, TheTrackersFrameCarriesTheTwistCovariance) {
  TrackingFrame frame;
  EXPECT_TRUE(frame.twist_covariance.isApprox(Matrix6d::Identity()));
  frame.odom_T_camera = somePose();
  frame.covariance = someCovariance(0.02, 0.01);
  frame.twist << 1.0, 0, 0, 0, 0, 0;
  frame.twist_covariance = someCovariance(0.1, 0.02);
  const CameraMounting mounting = CameraMounting::onBase(tiltedMounting());
  const ChildOdometry a = mounting.odometry(frame);
  const ChildOdometry b =
      mounting.odometry(frame.odom_T_camera, frame.covariance, frame.twist, frame.twist_covariance);
  EXPECT_TRUE(a.pose_covariance.isApprox(b.pose_covariance));
  EXPECT_TRUE(a.twist_covariance.isApprox(b.twist_covariance));
}

}  // namespace
}  // namespace ir_terrain::tracking
