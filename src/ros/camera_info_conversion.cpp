#include "ir_terrain/ros/camera_info_conversion.h"

#include <image_geometry/pinhole_camera_model.h>

#include <string>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::ros_io {

common::CameraIntrinsics intrinsicsFromCameraInfo(const sensor_msgs::CameraInfo& info,
                                                  bool rectified) {
  auto fail = [](const std::string& why) { throw common::InvalidInput("camera_info: " + why); };
  if (info.K[0] == 0 && info.K[4] == 0) {
    fail("K is all zero (the camera is not calibrated: run camera_calibration)");
  }
  if (rectified && info.P[0] == 0 && info.P[5] == 0) {
    fail("P is all zero, and ~rectified takes the intrinsics from P");
  }
  image_geometry::PinholeCameraModel model;
  try {
    model.fromCameraInfo(info);
  } catch (const image_geometry::Exception& e) {
    fail(e.what());
  }
  if (model.Tx() != 0 || model.Ty() != 0) {
    fail("P has Tx = " + std::to_string(model.Tx()) + ", Ty = " + std::to_string(model.Ty()) +
         " (the right camera of a stereo pair): give the left camera's camera_info");
  }
  common::CameraIntrinsics k;
  const cv::Size size = model.reducedResolution();
  k.width = size.width;
  k.height = size.height;
  if (rectified) {
    const cv::Matx34d& P = model.projectionMatrix();
    k.fx = P(0, 0), k.fy = P(1, 1), k.cx = P(0, 2), k.cy = P(1, 2);
    k.distortion.clear();
  } else {
    const cv::Matx33d& K = model.intrinsicMatrix();
    k.fx = K(0, 0), k.fy = K(1, 1), k.cx = K(0, 2), k.cy = K(1, 2);
    k.distortion_model = info.distortion_model;
    k.distortion = info.D;
  }
  try {
    k.validate();
  } catch (const common::InvalidParameter& e) {
    fail(e.what());
  }
  return k;
}

sensor_msgs::CameraInfo cameraInfoOf(const common::CameraIntrinsics& k,
                                     const std_msgs::Header& header) {
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = k.width;
  info.height = k.height;
  info.distortion_model = k.distortion_model;
  info.D = k.distortion;
  info.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0};
  return info;
}

}  // namespace ir_terrain::ros_io
