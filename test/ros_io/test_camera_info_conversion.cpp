// camera_info to intrinsics and back, without a master: K and D for a raw image, P for a
// rectified one, binning and ROI as image_geometry applies them, and the errors that name what is
// wrong with a camera_info.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/ros/camera_info_conversion.h"

namespace ir_terrain::ros_io {
namespace {

// A calibrated 640x512 thermal camera, raw: a wide lens, and image_proc's P (alpha 0).
sensor_msgs::CameraInfo calibratedCamera() {
  sensor_msgs::CameraInfo info;
  info.width = 640;
  info.height = 512;
  info.distortion_model = "plumb_bob";
  info.D = {-0.31, 0.11, 0.0012, -0.0008, 0.0};
  info.K = {560.0, 0, 322.5, 0, 558.0, 251.0, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {498.0, 0, 318.0, 0, 0, 520.0, 255.5, 0, 0, 0, 1, 0};
  return info;
}

std::string errorOf(const sensor_msgs::CameraInfo& info, bool rectified) {
  try {
    (void)intrinsicsFromCameraInfo(info, rectified);
  } catch (const common::InvalidInput& e) {
    return e.what();
  }
  return "(taken)";
}

TEST(CameraInfoConversion, ARawImageHasKAndTheDistortion) {
  const common::CameraIntrinsics k = intrinsicsFromCameraInfo(calibratedCamera(), false);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 512);
  EXPECT_DOUBLE_EQ(k.fx, 560.0);
  EXPECT_DOUBLE_EQ(k.fy, 558.0);
  EXPECT_DOUBLE_EQ(k.cx, 322.5);
  EXPECT_DOUBLE_EQ(k.cy, 251.0);
  EXPECT_EQ(k.distortion_model, "plumb_bob");
  EXPECT_EQ(k.distortion, calibratedCamera().D);
  EXPECT_TRUE(k.distorted());
}

TEST(CameraInfoConversion, ARectifiedImageHasPAndNoDistortion) {
  const common::CameraIntrinsics k = intrinsicsFromCameraInfo(calibratedCamera(), true);
  EXPECT_DOUBLE_EQ(k.fx, 498.0);
  EXPECT_DOUBLE_EQ(k.fy, 520.0);
  EXPECT_DOUBLE_EQ(k.cx, 318.0);
  EXPECT_DOUBLE_EQ(k.cy, 255.5);
  EXPECT_FALSE(k.distorted());
}

TEST(CameraInfoConversion, BinningAndRoiGiveTheIntrinsicsOfTheImageAsItArrives) {
  // A 2x2-binned image of a 320x256 region at (64, 32) of the sensor: 160x128 pixels.
  sensor_msgs::CameraInfo info = calibratedCamera();
  info.binning_x = info.binning_y = 2;
  info.roi.x_offset = 64;
  info.roi.y_offset = 32;
  info.roi.width = 320;
  info.roi.height = 256;
  const common::CameraIntrinsics k = intrinsicsFromCameraInfo(info, false);
  EXPECT_EQ(k.width, 160);
  EXPECT_EQ(k.height, 128);
  EXPECT_DOUBLE_EQ(k.fx, 280.0);
  EXPECT_DOUBLE_EQ(k.fy, 279.0);
  EXPECT_DOUBLE_EQ(k.cx, (322.5 - 64) / 2);
  EXPECT_DOUBLE_EQ(k.cy, (251.0 - 32) / 2);
  // The distortion acts on normalised coordinates, which binning and ROI leave as they are:
  // binned pixel u is sensor pixel 2u + x_offset (image_geometry's convention), and their ideal
  // pixels correspond the same way.
  const common::CameraIntrinsics full = intrinsicsFromCameraInfo(calibratedCamera(), false);
  std::vector<cv::Point2f> binned = {{10.0f, 12.0f}};
  std::vector<cv::Point2f> sensor = {{64.0f + 2 * 10.0f, 32.0f + 2 * 12.0f}};
  k.toIdealPixels(binned, binned);
  full.toIdealPixels(sensor, sensor);
  EXPECT_GT(std::abs(sensor[0].x - 84.0f), 5.0f) << "the corner is barely distorted";
  EXPECT_NEAR(binned[0].x, (sensor[0].x - 64.0f) / 2, 1e-3);
  EXPECT_NEAR(binned[0].y, (sensor[0].y - 32.0f) / 2, 1e-3);
}

TEST(CameraInfoConversion, IntrinsicsComeBackFromTheirOwnCameraInfo) {
  const common::CameraIntrinsics k = intrinsicsFromCameraInfo(calibratedCamera(), false);
  std_msgs::Header header;
  header.frame_id = "ir_optical";
  const sensor_msgs::CameraInfo info = cameraInfoOf(k, header);
  EXPECT_EQ(info.header.frame_id, "ir_optical");
  EXPECT_EQ(info.binning_x, 0u);
  EXPECT_EQ(info.roi.width, 0u);
  for (const bool rectified : {false, true}) {
    const common::CameraIntrinsics back = intrinsicsFromCameraInfo(info, rectified);
    EXPECT_EQ(back.width, k.width);
    EXPECT_EQ(back.height, k.height);
    EXPECT_DOUBLE_EQ(back.fx, k.fx);
    EXPECT_DOUBLE_EQ(back.fy, k.fy);
    EXPECT_DOUBLE_EQ(back.cx, k.cx);
    EXPECT_DOUBLE_EQ(back.cy, k.cy);
    EXPECT_EQ(back.distorted(), !rectified);
  }
}

TEST(CameraInfoConversion, ACameraInfoItCannotUseIsNamed) {
  sensor_msgs::CameraInfo uncalibrated = calibratedCamera();
  uncalibrated.K = {};
  EXPECT_NE(errorOf(uncalibrated, false).find("K is all zero"), std::string::npos)
      << errorOf(uncalibrated, false);

  sensor_msgs::CameraInfo no_p = calibratedCamera();
  no_p.P = {};
  EXPECT_NE(errorOf(no_p, true).find("P is all zero"), std::string::npos) << errorOf(no_p, true);

  sensor_msgs::CameraInfo fisheye = calibratedCamera();
  fisheye.distortion_model = "equidistant";
  fisheye.D = {0.1, 0.02, 0.0, 0.001};
  EXPECT_NE(errorOf(fisheye, false).find("'equidistant'"), std::string::npos)
      << errorOf(fisheye, false);
  EXPECT_EQ(errorOf(fisheye, true), "(taken)") << "rectified: the distortion is undone already";

  sensor_msgs::CameraInfo right = calibratedCamera();
  right.P[3] = -0.12 * 498.0;
  EXPECT_NE(errorOf(right, true).find("stereo pair"), std::string::npos) << errorOf(right, true);

  sensor_msgs::CameraInfo offside = calibratedCamera();
  offside.K[2] = 900.0;
  const std::string what = errorOf(offside, false);
  EXPECT_EQ(what.rfind("camera_info: ", 0), 0u) << what;
  EXPECT_NE(what.find("cx"), std::string::npos) << what;
}

}  // namespace
}  // namespace ir_terrain::ros_io
