#include "ir_terrain/offline/simulation/ir_renderer.h"

#include <algorithm>
#include <cmath>

namespace ir_terrain::offline::simulation {

IrRenderer::IrRenderer(const TerrainWorld& world, const IrAppearance& appearance,
                       const SensorModel& sensor, const common::CameraIntrinsics& intrinsics,
                       const RenderParams& params)
    : world_(world),
      appearance_(appearance),
      sensor_(sensor),
      intrinsics_(intrinsics),
      params_(params) {
  intrinsics_.validate();
  if (intrinsics_.distorted()) {
    // The lens moves every pixel: the ray of pixel (u, v) is that of its ideal pixel.
    std::vector<cv::Point2f> pixels;
    pixels.reserve(static_cast<size_t>(intrinsics_.width) * intrinsics_.height);
    for (int v = 0; v < intrinsics_.height; ++v) {
      for (int u = 0; u < intrinsics_.width; ++u) pixels.emplace_back(u, v);
    }
    intrinsics_.toIdealPixels(pixels, ideal_pixels_);
  }
}

void IrRenderer::render(const Eigen::Isometry3d& world_T_camera, int frame_index, double seconds,
                        cv::Mat& image, cv::Mat& labels) {
  const int w = intrinsics_.width, h = intrinsics_.height;
  radiance_.create(h, w, CV_32FC1);
  labels.create(h, w, CV_8UC1);
  const Eigen::Matrix3d R = world_T_camera.linear();
  const Eigen::Vector3d origin = world_T_camera.translation();
  const double pixel_angle = 1.0 / std::sqrt(intrinsics_.fx * intrinsics_.fy);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* out = radiance_.ptr<float>(v);
      std::uint8_t* lab = labels.ptr<std::uint8_t>(v);
      for (int u = 0; u < w; ++u) {
        const Eigen::Vector3d ray_cam =
            ideal_pixels_.empty()
                ? intrinsics_.ray(u, v)
                : intrinsics_.ray(ideal_pixels_[static_cast<size_t>(v) * w + u].x,
                                  ideal_pixels_[static_cast<size_t>(v) * w + u].y);
        const double ray_len = ray_cam.norm();
        const Eigen::Vector3d dir = R * (ray_cam / ray_len);
        const RayHit hit = world_.castRay(origin, dir, params_.max_range_m);
        const common::TerrainClass label = world_.classify(hit);
        lab[u] = static_cast<std::uint8_t>(label);
        // Footprint: the pixel's solid angle at distance t, stretched by the incidence angle;
        // the geometric mean of the two axes keeps grazing ground from blurring too much.
        const double incidence = std::max(std::abs(hit.normal.dot(dir)), 0.02);
        // Off-axis pixels subtend cos^2 of the on-axis angle; ray_len = 1 / cos.
        const double footprint = hit.t * pixel_angle / (ray_len * ray_len) / std::sqrt(incidence);
        out[u] = static_cast<float>(appearance_.radiance(hit, label, dir, footprint));
      }
    }
  });
  sensor_.expose(radiance_, frame_index, seconds, image);
}

}  // namespace ir_terrain::offline::simulation
