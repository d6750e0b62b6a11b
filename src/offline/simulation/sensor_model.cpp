#include "ir_terrain/offline/simulation/sensor_model.h"

#include <cmath>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/offline/simulation/procedural_noise.h"

namespace ir_terrain::offline::simulation {

void SensorParams::validate() const {
  const char* owner = "SensorParams";
  common::requireRange(owner, "noise_sigma", noise_sigma, 0, 100);
  common::requireParameter(vignetting >= 0 && vignetting < 1, owner, "vignetting", vignetting,
                           "must be in [0, 1)");
  common::requireParameter(gain_drift >= 0 && gain_drift < 1, owner, "gain_drift", gain_drift,
                           "must be in [0, 1)");
  common::requireParameter(gain_drift_period_s > 0, owner, "gain_drift_period_s",
                           gain_drift_period_s, "must be > 0");
  common::requireParameter(bit_depth == 8 || bit_depth == 16, owner, "bit_depth", bit_depth,
                           "must be 8 or 16");
  common::requireParameter(raw_gain > 0 && raw_offset >= 0 && raw_offset + 255 * raw_gain <= 65535,
                           owner, "raw_gain", raw_gain,
                           "with raw_offset must map 0-255 into 0-65535");
}

SensorModel::SensorModel(const SensorParams& params) : params_(params) {
  params_.validate();
}

void SensorModel::expose(const cv::Mat& radiance, int frame_index, double seconds,
                         cv::Mat& image) const {
  CV_Assert(radiance.type() == CV_32FC1);
  image.create(radiance.size(), outputType());
  const double gain =
      1.0 + params_.gain_drift * std::sin(2 * M_PI * seconds / params_.gain_drift_period_s);
  const double cx = 0.5 * (radiance.cols - 1), cy = 0.5 * (radiance.rows - 1);
  const double inv_r2 = 1.0 / (cx * cx + cy * cy + 1e-9);
  const std::uint32_t frame_seed = hashLattice(frame_index, 0, 0, params_.seed + 4242);
  cv::parallel_for_(cv::Range(0, radiance.rows), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const float* in = radiance.ptr<float>(r);
      for (int c = 0; c < radiance.cols; ++c) {
        double v = in[c] * gain;
        if (params_.vignetting > 0) {
          const double d2 = ((c - cx) * (c - cx) + (r - cy) * (r - cy)) * inv_r2;
          v *= 1.0 - params_.vignetting * d2;
        }
        if (params_.noise_sigma > 0) {
          // Box-Muller from two independent hashes of the pixel.
          const double u1 = hashToUnit(hashLattice(c, r, 0, frame_seed)) + 1e-9;
          const double u2 = hashToUnit(hashLattice(c, r, 1, frame_seed));
          v += params_.noise_sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
        }
        if (params_.bit_depth == 16) {
          image.ptr<std::uint16_t>(r)[c] =
              cv::saturate_cast<std::uint16_t>(params_.raw_offset + params_.raw_gain * v);
        } else {
          image.ptr<std::uint8_t>(r)[c] = cv::saturate_cast<std::uint8_t>(v);
        }
      }
    }
  });
}

}  // namespace ir_terrain::offline::simulation
