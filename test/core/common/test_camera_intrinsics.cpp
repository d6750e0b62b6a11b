#include <gtest/gtest.h>

#include <string>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {
namespace {

TEST(CameraIntrinsics, CroppedRowsMoveThePrincipalPointWithThem) {
  CameraIntrinsics boson = CameraIntrinsics::fromFieldOfView(640, 514, 50.0);
  boson.cy = 258.0;
  const CameraIntrinsics k = boson.withRowsCropped(2, 0);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 512);
  EXPECT_DOUBLE_EQ(k.cy, 256.0);
  EXPECT_DOUBLE_EQ(k.cx, boson.cx);
  EXPECT_DOUBLE_EQ(k.fx, boson.fx);
  EXPECT_DOUBLE_EQ(k.fy, boson.fy);
  // A point projects to the same scene ray: row v of the cropped image is row v + 2 of the frame.
  const Eigen::Vector3d p(0.3, -0.2, 4.0);
  Eigen::Vector2d full, cropped;
  ASSERT_TRUE(boson.project(p, &full));
  ASSERT_TRUE(k.project(p, &cropped));
  EXPECT_NEAR(cropped.y(), full.y() - 2.0, 1e-12);
  EXPECT_NEAR(cropped.x(), full.x(), 1e-12);
  k.validate();

  const CameraIntrinsics bottom = boson.withRowsCropped(0, 2);
  EXPECT_EQ(bottom.height, 512);
  EXPECT_DOUBLE_EQ(bottom.cy, boson.cy);
}

TEST(CameraIntrinsics, CroppingEveryRowIsRefusedWithTheCounts) {
  const CameraIntrinsics k = CameraIntrinsics::fromFieldOfView(160, 120, 57.0);
  for (const auto& [top, bottom] : {std::pair{60, 60}, std::pair{-1, 0}, std::pair{0, 200}}) {
    try {
      (void)k.withRowsCropped(top, bottom);
      ADD_FAILURE() << "cropping " << top << " and " << bottom << " rows was taken";
    } catch (const InvalidParameter& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::to_string(top) + ", " + std::to_string(bottom)), std::string::npos)
          << what;
      EXPECT_NE(what.find("120 rows"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace ir_terrain::common
