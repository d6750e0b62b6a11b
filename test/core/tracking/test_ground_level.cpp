#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/tracking/camera_mounting.h"
#include "ir_terrain/tracking/ground_level.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::tracking {
namespace {

using common::kDeg;

Eigen::Vector3d tilted(double pitch_deg) {
  return Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ();
}

TEST(GroundLevel, AveragesTheFitsThatAgreeAndSkipsEmptyAndDisagreeingOnes) {
  GroundLevel level;
  EXPECT_FALSE(level.known());
  EXPECT_TRUE(level.up().isApprox(Eigen::Vector3d::UnitZ())) << "before: the level assumption";
  level.add(Eigen::Vector3d::Zero());  // no plane this frame
  EXPECT_EQ(level.fits(), 0);
  level.add(tilted(7.0));
  level.add(tilted(30.0));  // a bank, not the ground the others see
  level.add(tilted(6.0));
  EXPECT_FALSE(level.known()) << "two fits agree, three are needed";
  level.add(tilted(8.0));
  ASSERT_TRUE(level.known());
  EXPECT_NEAR(std::acos(std::min(1.0, level.up().dot(tilted(7.0)))), 0.0, 0.01 * kDeg);
  level.add(tilted(20.0));  // once known, it stays
  EXPECT_NEAR(std::acos(std::min(1.0, level.up().dot(tilted(7.0)))), 0.0, 0.01 * kDeg);
  level.reset();
  EXPECT_FALSE(level.known());
  EXPECT_EQ(level.fits(), 0);
}

TEST(GroundLevel, AFirstFitThatIsWrongDoesNotBlockTheOthers) {
  GroundLevel level;
  level.add(tilted(25.0));
  for (double pitch : {-3.0, -2.0, -4.0}) level.add(tilted(pitch));
  ASSERT_TRUE(level.known());
  EXPECT_NEAR(std::acos(std::min(1.0, level.up().dot(tilted(-3.0)))), 0.0, 0.01 * kDeg);
}

TEST(CameraMounting, LevelledOdomPutsTheGroundsUpOnZAndKeepsTheHeading) {
  // The tracker's first camera pose, 7 deg down in truth: its odom sees the ground's up tilted
  // 7 deg towards -x (forward is +x).
  const Eigen::Vector3d up = tilted(-7.0);
  const CameraMounting m = CameraMounting::cameraLevelled(up);
  EXPECT_TRUE((m.odomTTracker().linear() * up).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  const Eigen::Isometry3d camera = m.odomTCamera(initialOdomTCamera());
  const Eigen::Vector3d optical_axis = camera.linear().col(2);
  EXPECT_NEAR(std::asin(optical_axis.z()) / kDeg, -7.0, 1e-9) << "the camera looks 7 deg down";
  EXPECT_NEAR(optical_axis.y(), 0.0, 1e-12) << "no heading is made up";
  EXPECT_TRUE(camera.translation().isZero());
  EXPECT_THROW(CameraMounting::cameraLevelled(Eigen::Vector3d::Zero()), common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::tracking
