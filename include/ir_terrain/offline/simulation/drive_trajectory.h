// The camera's path through the world: it drives along the road's centre line at constant
// speed, its yaw following the road, with small bumps in height, roll and pitch. The camera
// looks forward and slightly down; its optical frame follows REP-103 (z forward, x right,
// y down) and is rigidly mounted on a body frame (x forward, y left, z up).
#pragma once

#include <cstdint>

#include "ir_terrain/common/stamped_pose.h"
#include "ir_terrain/offline/simulation/terrain_world.h"

namespace ir_terrain::offline::simulation {

struct DriveParams {
  double speed_mps = 4.0;         ///< along the road
  double camera_height_m = 1.6;   ///< above the ground, before bumps
  double tilt_down_deg = 7.0;     ///< pitch of the optical axis below the horizontal
  double lateral_offset_m = 0.4;  ///< right of the centre line (positive = right)
  double bump_roll_deg = 1.2;     ///< amplitude of roll bumps
  double bump_pitch_deg = 1.0;    ///< amplitude of pitch bumps
  double bump_height_m = 0.03;    ///< amplitude of vertical bumps
  double start_x_m = 0.0;         ///< where the drive starts along x
  double fps = 30.0;
  double start_stamp = 1700000000.0;  ///< time stamp of the first frame, s
  std::uint32_t seed = 1;

  void validate() const;  ///< throws InvalidParameter naming the field and value

  /// The camera's mounting on the rover's base frame (base_link: on the ground below the
  /// camera, x forward, y left, z up): camera_height_m above it, the optical frame pitched down
  /// by tilt_down_deg. The bumps move the base; the mounting is rigid, so the base's pose is
  /// the camera's through it (world_T_base = world_T_camera * baseTCamera().inverse()).
  Eigen::Isometry3d baseTCamera() const;
};

class DriveTrajectory {
 public:
  DriveTrajectory(const TerrainWorld& world, const DriveParams& params);

  /// Camera pose at frame `index` (0-based), stamped start_stamp + index / fps.
  common::StampedPose frame(int index) const;
  /// Camera pose at `seconds` after the start.
  Eigen::Isometry3d worldTcameraAt(double seconds) const;
  /// x reached after `seconds`, integrating the speed along the curved road.
  double xAt(double seconds) const;

 private:
  const TerrainWorld& world_;
  DriveParams params_;
};

}  // namespace ir_terrain::offline::simulation
