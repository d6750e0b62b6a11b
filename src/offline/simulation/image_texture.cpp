#include "ir_terrain/offline/simulation/image_texture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::offline::simulation {

ImageTexture ImageTexture::load(const std::string& path, double tile_size_m) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (raw.empty())
    throw common::InvalidParameter("texture file '" + path + "' cannot be read as an image");
  cv::Mat gray = raw;
  if (gray.channels() == 3) cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY);
  if (gray.channels() == 4) cv::cvtColor(raw, gray, cv::COLOR_BGRA2GRAY);
  if (gray.depth() == CV_16U) gray.convertTo(gray, CV_8U, 1.0 / 257.0);
  if (gray.type() != CV_8UC1) {
    throw common::InvalidParameter("texture file '" + path + "' is not an 8- or 16-bit image");
  }
  if (gray.cols < 4 || gray.rows < 4) {
    throw common::InvalidParameter("texture file '" + path + "' is smaller than 4x4 pixels");
  }
  return ImageTexture(gray, tile_size_m);
}

ImageTexture::ImageTexture(const cv::Mat& gray8, double tile_size_m) {
  if (!(tile_size_m > 0)) throw common::InvalidParameter("texture tile size must be > 0 m");
  texel_m_ = tile_size_m / gray8.cols;
  cv::Mat level;
  gray8.convertTo(level, CV_32F);
  mean_ = cv::mean(level)[0];
  levels_.push_back(level);
  while (level.cols > 1 && level.rows > 1) {
    cv::Mat half;
    cv::resize(level, half, cv::Size(std::max(1, level.cols / 2), std::max(1, level.rows / 2)), 0,
               0, cv::INTER_AREA);
    levels_.push_back(half);
    level = half;
  }
}

double ImageTexture::sampleLevel(int level, double u_px, double v_px) const {
  const cv::Mat& img = levels_[level];
  const double x = u_px - 0.5, y = v_px - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double tx = x - fx, ty = y - fy;
  auto wrap = [](long i, int n) { return static_cast<int>(((i % n) + n) % n); };
  const int x0 = wrap(static_cast<long>(fx), img.cols),
            x1 = wrap(static_cast<long>(fx) + 1, img.cols);
  const int y0 = wrap(static_cast<long>(fy), img.rows),
            y1 = wrap(static_cast<long>(fy) + 1, img.rows);
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y1);
  return (r0[x0] * (1 - tx) + r0[x1] * tx) * (1 - ty) + (r1[x0] * (1 - tx) + r1[x1] * tx) * ty;
}

double ImageTexture::sample(double u_m, double v_m, double footprint_m) const {
  const double lod = std::log2(std::max(footprint_m / texel_m_, 1.0));
  const int max_level = static_cast<int>(levels_.size()) - 1;
  const int l0 = std::min(static_cast<int>(lod), max_level);
  const int l1 = std::min(l0 + 1, max_level);
  const double blend = std::clamp(lod - l0, 0.0, 1.0);
  auto at = [&](int l) {
    const double scale = static_cast<double>(levels_[l].cols) / levels_[0].cols;
    return sampleLevel(l, u_m / texel_m_ * scale, v_m / texel_m_ * scale);
  };
  return l0 == l1 ? at(l0) : at(l0) * (1 - blend) + at(l1) * blend;
}

}  // namespace ir_terrain::offline::simulation
