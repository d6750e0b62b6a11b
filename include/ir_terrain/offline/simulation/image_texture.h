// A grayscale photograph tiled over a surface in world coordinates, filtered by distance through
// a mip-map pyramid (trilinear: bilinear in the two nearest levels, blended by footprint).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::offline::simulation {

class ImageTexture {
 public:
  /// Loads an 8- or 16-bit grayscale (or colour, converted) image that covers `tile_size_m`
  /// metres along its width. Throws InvalidParameter naming the file if it cannot be read.
  static ImageTexture load(const std::string& path, double tile_size_m);
  /// Builds a texture from a CV_8UC1 image (tests).
  ImageTexture(const cv::Mat& gray8, double tile_size_m);

  /// Radiance (0-255) at surface coordinates (u, v) in metres, for a pixel footprint in metres.
  double sample(double u_m, double v_m, double footprint_m) const;
  double mean() const { return mean_; }

 private:
  double sampleLevel(int level, double u_px, double v_px) const;

  std::vector<cv::Mat> levels_;  // CV_32F, level 0 full size, each level half the previous
  double texel_m_ = 0.01;
  double mean_ = 0;
};

}  // namespace ir_terrain::offline::simulation
