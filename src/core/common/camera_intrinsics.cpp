#include "ir_terrain/common/camera_intrinsics.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "yaml_text_check.h"

namespace ir_terrain::common {

CameraIntrinsics CameraIntrinsics::fromFieldOfView(int width, int height, double hfov_deg) {
  if (!(hfov_deg > 1.0 && hfov_deg < 179.0)) {
    failParameter("horizontal field of view", formatValue(hfov_deg) + " deg",
                  "must be in (1, 179)");
  }
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * width / std::tan(0.5 * hfov_deg * common::kDeg);
  // Principal point at the geometric centre in OpenCV's pixel-centre convention.
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

void CameraIntrinsics::validate() const {
  // "camera intrinsics: <field>", not an owner's type name: messages about camera.yaml say so.
  auto fail = [](const std::string& field, double value, const char* rule) {
    failParameter("camera intrinsics: " + field, formatValue(value), rule);
  };
  if (width < 1 || width > 16384) fail("width", width, "must be in [1, 16384]");
  if (height < 1 || height > 16384) fail("height", height, "must be in [1, 16384]");
  if (!std::isfinite(fx) || fx <= 0) fail("fx", fx, "must be finite and > 0");
  if (!std::isfinite(fy) || fy <= 0) fail("fy", fy, "must be finite and > 0");
  if (!std::isfinite(cx) || cx < 0 || cx > width) fail("cx", cx, "must lie inside the image");
  if (!std::isfinite(cy) || cy < 0 || cy > height) fail("cy", cy, "must lie inside the image");
  for (size_t i = 0; i < distortion.size(); ++i) {
    if (!std::isfinite(distortion[i])) {
      fail("distortion[" + std::to_string(i) + "]", distortion[i], "must be finite");
    }
  }
  if (!distorted()) return;
  const size_t n = distortion.size();
  auto failModel = [&](const std::string& rule) {
    failParameter("camera intrinsics: distortion model",
                  "'" + distortion_model + "' with " + std::to_string(n) + " coefficients", rule);
  };
  if (distortion_model == "plumb_bob") {
    if (n != 4 && n != 5) failModel("plumb_bob has 4 or 5 coefficients (k1 k2 p1 p2 [k3])");
  } else if (distortion_model == "rational_polynomial") {
    if (n != 8) failModel("rational_polynomial has 8 coefficients (k1 k2 p1 p2 k3 k4 k5 k6)");
  } else {
    failModel(std::string("is not one this package applies (") + kDistortionModels +
              "); rectify the images first and give the intrinsics of their projection");
  }
}

bool CameraIntrinsics::distorted() const {
  for (double d : distortion) {
    if (d != 0) return true;
  }
  return false;
}

void CameraIntrinsics::toIdealPixels(const std::vector<cv::Point2f>& image,
                                     std::vector<cv::Point2f>& ideal) const {
  if (!distorted() || image.empty()) {
    if (&ideal != &image) ideal = image;
    return;
  }
  // OpenCV's default stops after 5 fixed-point steps, off by pixels in the corners of a
  // wide lens; these run to convergence (epsilon 1e-9), at most 50.
  const cv::TermCriteria until(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-9);
  const cv::Mat K(this->K());
  std::vector<cv::Point2f> out;
  cv::undistortPoints(image, out, K, distortion, cv::noArray(), K, until);
  ideal = std::move(out);
}

void CameraIntrinsics::toImagePixels(const std::vector<cv::Point2f>& ideal,
                                     std::vector<cv::Point2f>& image) const {
  if (!distorted() || ideal.empty()) {
    if (&image != &ideal) image = ideal;
    return;
  }
  std::vector<cv::Point3f> rays(ideal.size());
  for (size_t i = 0; i < ideal.size(); ++i) {
    rays[i] = {static_cast<float>((ideal[i].x - cx) / fx),
               static_cast<float>((ideal[i].y - cy) / fy), 1.0f};
  }
  std::vector<cv::Point2f> out, back;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K(), distortion, out);
  // Beyond the range the lens was calibrated on, the polynomial folds back: a point far outside
  // the image can land inside it. Such points are those that do not undistort to themselves.
  toIdealPixels(out, back);
  constexpr float kFoldTolerancePx = 0.05f;
  for (size_t i = 0; i < out.size(); ++i) {
    const cv::Point2f d = back[i] - ideal[i];
    if (!(std::abs(d.x) <= kFoldTolerancePx && std::abs(d.y) <= kFoldTolerancePx)) {
      out[i] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN()};
    }
  }
  image = std::move(out);
}

CameraIntrinsics CameraIntrinsics::withRowsCropped(int top, int bottom) const {
  if (top < 0 || bottom < 0 || top + bottom >= height) {
    failParameter("rows cropped (top, bottom)", std::to_string(top) + ", " + std::to_string(bottom),
                  "must be >= 0 and leave at least one of the " + std::to_string(height) + " rows");
  }
  CameraIntrinsics k = *this;
  k.height = height - top - bottom;
  k.cy = cy - top;
  return k;
}

bool CameraIntrinsics::project(const Eigen::Vector3d& p, Eigen::Vector2d* uv) const {
  if (p.z() <= 1e-9) return false;
  *uv = {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  return true;
}

namespace {

void writeMatrix(std::ostream& out, const std::string& name, int rows, int cols,
                 const std::vector<double>& data) {
  out << name << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  for (size_t i = 0; i < data.size(); ++i) out << (i ? ", " : "") << data[i];
  out << "]\n";
}

std::vector<double> readMatrix(const cv::FileNode& root, const std::string& path,
                               const std::string& name, size_t expected) {
  if (!root[name].isMap()) {
    throw FileFormatError(path + ": field '" + name + "' is missing or not a matrix");
  }
  const cv::FileNode data = root[name]["data"];
  if (data.empty() || !data.isSeq()) {
    throw FileFormatError(path + ": field '" + name + ".data' is missing or not a list");
  }
  std::vector<double> values;
  for (const auto& v : data) {
    if (!v.isReal() && !v.isInt()) {
      throw FileFormatError(path + ": field '" + name +
                            ".data' holds a value that is not a number");
    }
    values.push_back(static_cast<double>(v));
  }
  if (expected && values.size() != expected) {
    throw FileFormatError(path + ": field '" + name + ".data' has " +
                          std::to_string(values.size()) + " values, expected " +
                          std::to_string(expected));
  }
  return values;
}

CameraIntrinsics readCameraInfo(const std::string& path, const cv::FileNode& root) {
  if (!root.isMap()) throw FileFormatError(path + ": not a camera_info YAML (no fields)");
  CameraIntrinsics k;
  if (root["image_width"].empty() || root["image_height"].empty()) {
    throw FileFormatError(path + ": field 'image_width' or 'image_height' is missing");
  }
  if (!root["image_width"].isInt() || !root["image_height"].isInt()) {
    throw FileFormatError(path + ": field 'image_width' or 'image_height' is not a whole number");
  }
  k.width = static_cast<int>(root["image_width"]);
  k.height = static_cast<int>(root["image_height"]);
  if (!root["camera_name"].empty()) k.camera_name = static_cast<std::string>(root["camera_name"]);
  const auto m = readMatrix(root, path, "camera_matrix", 9);
  k.fx = m[0];
  k.cx = m[2];
  k.fy = m[4];
  k.cy = m[5];
  if (!root["distortion_model"].empty()) {
    k.distortion_model = static_cast<std::string>(root["distortion_model"]);
  }
  if (!root["distortion_coefficients"].empty()) {
    k.distortion = readMatrix(root, path, "distortion_coefficients", 0);
  }
  try {
    k.validate();
  } catch (const InvalidParameter& e) {
    throw FileFormatError(path + ": " + e.what());
  }
  return k;
}

}  // namespace

void writeCameraYaml(const std::string& path, const CameraIntrinsics& k) {
  std::ofstream out(path);
  if (!out) throw FileFormatError(path + ": cannot be written");
  out << std::setprecision(12);
  out << "image_width: " << k.width << "\nimage_height: " << k.height
      << "\ncamera_name: " << k.camera_name << "\n";
  writeMatrix(out, "camera_matrix", 3, 3, {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1});
  out << "distortion_model: " << k.distortion_model << "\n";
  writeMatrix(out, "distortion_coefficients", 1, static_cast<int>(k.distortion.size()),
              k.distortion);
  writeMatrix(out, "rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  writeMatrix(out, "projection_matrix", 3, 4, {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0});
  if (!out) throw FileFormatError(path + ": write failed");
}

CameraIntrinsics readCameraYaml(const std::string& path) {
  const cv::FileStorage fs = openCheckedYaml(path, "camera_info YAML");
  try {
    return readCameraInfo(path, fs.root());
  } catch (const cv::Exception& e) {
    // Every field is checked before it is read; this names what OpenCV found that was not.
    throw FileFormatError(path + ": not a valid camera_info YAML (" + e.msg + ")");
  }
}

}  // namespace ir_terrain::common
