// Intrinsics of a camera, as in a ROS camera_info: a pinhole (K) and the lens distortion (D) that
// moves its pixels to where the image has them. Pixel coordinates follow OpenCV: the centre of
// pixel (u, v) is at (u, v). "Ideal" pixels are the pinhole's: a point X in the optical frame
// (z forward, x right, y down) lands on the ideal pixel (fx X/Z + cx, fy Y/Z + cy), and the
// distortion model (OpenCV's, which ROS's plumb_bob and rational_polynomial name) takes it to
// the image pixel. ray() and project() are of ideal pixels; toIdealPixels() and toImagePixels()
// convert.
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
  std::vector<double> distortion = {0, 0, 0, 0, 0};  ///< plumb_bob: k1 k2 p1 p2 k3

  /// The distortion models taken: "plumb_bob" (4 or 5 coefficients: k1 k2 p1 p2 [k3]) and
  /// "rational_polynomial" (8: k1 k2 p1 p2 k3 k4 k5 k6). All-zero coefficients (or none) are no
  /// distortion whatever the model's name.
  static constexpr const char* kDistortionModels = "plumb_bob, rational_polynomial";

  /// Intrinsics of a camera of the given size and horizontal field of view (degrees), square
  /// pixels, principal point at the image centre.
  static CameraIntrinsics fromFieldOfView(int width, int height, double hfov_deg);

  /// Throws InvalidParameter naming the field when a value is not usable (sizes, finite and
  /// positive focal lengths, principal point inside the image, a distortion model it can apply
  /// with its number of finite coefficients).
  void validate() const;

  /// True when a distortion coefficient is not zero: image pixels differ from ideal ones.
  bool distorted() const;

  /// Image pixels to the ideal (undistorted) pixels of the same K; a copy when not distorted.
  /// Up to 50 fixed-point steps (round trip within 1e-3 px on a wide thermal lens; in place is
  /// allowed).
  void toIdealPixels(const std::vector<cv::Point2f>& image, std::vector<cv::Point2f>& ideal) const;
  /// Ideal pixels to the image's (the distortion applied); a copy when not distorted. A point
  /// the distortion cannot take one to one (far outside the image, where the polynomial folds
  /// back) comes out as NaN, so that it lands nowhere.
  void toImagePixels(const std::vector<cv::Point2f>& ideal, std::vector<cv::Point2f>& image) const;

  /// The intrinsics of the image without its first `top` and last `bottom` rows (e.g. the
  /// telemetry rows of a Boson or Lepton frame): height and cy shrink, nothing else changes.
  /// Throws InvalidParameter when the counts are negative or leave no row.
  CameraIntrinsics withRowsCropped(int top, int bottom) const;

  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }

  /// Unit-free ray direction (z = 1) through the ideal pixel (u, v), in the optical frame.
  Eigen::Vector3d ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }

  /// Ideal pixel of a point in the optical frame; returns false when it is behind the camera.
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* uv) const;
};

/// Writes intrinsics as the YAML of ROS camera_calibration_parsers (camera.yaml).
void writeCameraYaml(const std::string& path, const CameraIntrinsics& intrinsics);

/// Reads a ROS camera_info YAML; throws FileFormatError naming the file and the field.
CameraIntrinsics readCameraYaml(const std::string& path);

}  // namespace ir_terrain::common
