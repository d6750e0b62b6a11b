// Pinhole intrinsics of a camera, as in a ROS camera_info (images are rectified: distortion is
// kept for the record only). Pixel coordinates follow OpenCV: the centre of pixel (u, v) is at
// (u, v), and a point X in the optical frame (z forward, x right, y down) projects to
// (fx X/Z + cx, fy Y/Z + cy).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace ir_terrain::common {

struct CameraIntrinsics {
  int width = 640;
  int height = 512;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::string camera_name = "ir";
  std::string distortion_model = "plumb_bob";
  std::vector<double> distortion = {0, 0, 0, 0, 0};

  /// Intrinsics of a camera of the given size and horizontal field of view (degrees), square
  /// pixels, principal point at the image centre.
  static CameraIntrinsics fromFieldOfView(int width, int height, double hfov_deg);

  /// Throws InvalidParameter naming the field when a value is not usable (sizes, finite and
  /// positive focal lengths, principal point inside the image).
  void validate() const;

  /// The intrinsics of the image without its first `top` and last `bottom` rows (e.g. the
  /// telemetry rows of a Boson or Lepton frame): height and cy shrink, nothing else changes.
  /// Throws InvalidParameter when the counts are negative or leave no row.
  CameraIntrinsics withRowsCropped(int top, int bottom) const;

  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }

  /// Unit-free ray direction (z = 1) through the centre of pixel (u, v), in the optical frame.
  Eigen::Vector3d ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }

  /// Projection of a point in the optical frame; returns false when it is behind the camera.
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* uv) const;
};

/// Writes intrinsics as the YAML of ROS camera_calibration_parsers (camera.yaml).
void writeCameraYaml(const std::string& path, const CameraIntrinsics& intrinsics);

/// Reads a ROS camera_info YAML; throws FileFormatError naming the file and the field.
CameraIntrinsics readCameraYaml(const std::string& path);

}  // namespace ir_terrain::common
