// The camera's sensor: turns a radiance image (CV_32F, 8-bit grey levels) into the image the
// camera outputs. Optional effects: Gaussian noise, vignetting, a slow gain drift, and a
// 16-bit mode whose values occupy a narrow band of the 16-bit range, as raw thermal counts do.
// Noise is drawn from a hash of (seed, frame, pixel), so a frame is reproducible on its own.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace ir_terrain::offline::simulation {

struct SensorParams {
  double noise_sigma = 1.5;           ///< grey levels (8-bit scale), 0 = off
  double vignetting = 0.15;           ///< relative loss at the image corners, 0 = off
  double gain_drift = 0.0;            ///< relative amplitude of the gain's slow change, 0 = off
  double gain_drift_period_s = 12.0;  ///< period of the drift
  int bit_depth = 8;                  ///< 8 (mono8) or 16 (mono16)
  double raw_offset = 7400;           ///< 16-bit mode: counts at radiance 0
  double raw_gain = 8;                ///< 16-bit mode: counts per grey level
  std::uint32_t seed = 1;

  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class SensorModel {
 public:
  explicit SensorModel(const SensorParams& params);

  /// `radiance` is CV_32FC1; the output is CV_8UC1 or CV_16UC1 by bit_depth.
  void expose(const cv::Mat& radiance, int frame_index, double seconds, cv::Mat& image) const;

  int outputType() const { return params_.bit_depth == 16 ? CV_16UC1 : CV_8UC1; }

 private:
  SensorParams params_;
};

}  // namespace ir_terrain::offline::simulation
