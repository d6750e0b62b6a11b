#include "ir_terrain/offline/simulation/drive_trajectory.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/optical_frame.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/offline/simulation/procedural_noise.h"

namespace ir_terrain::offline::simulation {

namespace {

using common::kDeg;

// Sum of three incommensurate sinusoids: smooth, bounded by `amplitude`, never periodic-looking.
double bump(double t, double amplitude, std::uint32_t seed) {
  static const double kFreqHz[3] = {0.37, 0.93, 2.3};
  static const double kWeight[3] = {0.5, 0.3, 0.2};
  double sum = 0;
  for (int i = 0; i < 3; ++i) {
    const double phase = hashToUnit(hashLattice(i, 0, 0, seed)) * 2 * M_PI;
    sum += kWeight[i] * std::sin(2 * M_PI * kFreqHz[i] * t + phase);
  }
  return amplitude * sum;
}

}  // namespace

void DriveParams::validate() const {
  const auto require = [](bool ok, const char* field, double value, const char* rule) {
    common::requireParameter(ok, "DriveParams", field, value, rule);
  };
  require(speed_mps >= 0 && speed_mps <= 40, "speed_mps", speed_mps, "must be in [0, 40]");
  require(camera_height_m > 0.2 && camera_height_m < 20, "camera_height_m", camera_height_m,
          "must be in (0.2, 20)");
  require(std::abs(tilt_down_deg) < 60, "tilt_down_deg", tilt_down_deg, "must be in (-60, 60)");
  require(std::abs(bump_roll_deg) < 20, "bump_roll_deg", bump_roll_deg, "must be below 20");
  require(std::abs(bump_pitch_deg) < 20, "bump_pitch_deg", bump_pitch_deg, "must be below 20");
  require(bump_height_m >= 0 && bump_height_m < camera_height_m / 2, "bump_height_m", bump_height_m,
          "must be in [0, camera_height_m / 2)");
  require(fps > 0 && fps <= 1000, "fps", fps, "must be in (0, 1000]");
  require(std::isfinite(start_stamp) && start_stamp >= 0, "start_stamp", start_stamp,
          "must be finite and >= 0");
}

Eigen::Isometry3d DriveParams::baseTCamera() const {
  // As worldTcameraAt() composes the camera: body pitched by the tilt, optical axes in the body.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(tilt_down_deg * kDeg, Eigen::Vector3d::UnitY()) * common::bodyROptical();
  T.translation() = Eigen::Vector3d(0, 0, camera_height_m);
  return T;
}

DriveTrajectory::DriveTrajectory(const TerrainWorld& world, const DriveParams& params)
    : world_(world), params_(params) {
  params_.validate();
}

double DriveTrajectory::xAt(double seconds) const {
  // Travel along the centre line: dx/dt = v / sqrt(1 + y'(x)^2), integrated from the start with
  // midpoint steps of at most 5 ms. A pure function of the time, so any frame can be rendered
  // alone and in any order.
  constexpr double kMaxStep = 0.005;
  const int steps = std::max(1, static_cast<int>(std::ceil(seconds / kMaxStep)));
  const double dt = seconds / steps;
  double x = params_.start_x_m;
  for (int i = 0; i < steps; ++i) {
    const double s1 = world_.roadSlope(x);
    const double xm = x + 0.5 * dt * params_.speed_mps / std::sqrt(1 + s1 * s1);
    const double s2 = world_.roadSlope(xm);
    x += dt * params_.speed_mps / std::sqrt(1 + s2 * s2);
  }
  return x;
}

Eigen::Isometry3d DriveTrajectory::worldTcameraAt(double seconds) const {
  const double x = xAt(seconds);
  const double slope = world_.roadSlope(x);
  const double yaw = std::atan(slope);
  // Offset to the right of the centre line, perpendicular to the road.
  const Eigen::Vector2d normal_left(-std::sin(yaw), std::cos(yaw));
  const Eigen::Vector2d xy =
      Eigen::Vector2d(x, world_.roadCenterY(x)) - params_.lateral_offset_m * normal_left;
  const double z = params_.camera_height_m + bump(seconds, params_.bump_height_m, params_.seed + 1);
  const double roll = bump(seconds, params_.bump_roll_deg * kDeg, params_.seed + 2);
  const double pitch =
      params_.tilt_down_deg * kDeg + bump(seconds, params_.bump_pitch_deg * kDeg, params_.seed + 3);

  // Body: x forward, y left, z up; positive pitch about body y tips the nose down.
  const Eigen::Matrix3d world_R_body = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                           .toRotationMatrix();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = world_R_body * common::bodyROptical();
  pose.translation() = Eigen::Vector3d(xy.x(), xy.y(), z);
  return pose;
}

common::StampedPose DriveTrajectory::frame(int index) const {
  const double seconds = index / params_.fps;
  return {params_.start_stamp + seconds, worldTcameraAt(seconds)};
}

}  // namespace ir_terrain::offline::simulation
