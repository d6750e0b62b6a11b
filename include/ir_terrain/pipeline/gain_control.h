// Automatic gain control for thermal cameras: 16-bit counts (which occupy a narrow band of the
// 16-bit range) mapped to 8 bits by a robust percentile stretch, never by dividing by 256.
//
// adaptive: each frame, the low and high percentiles of the counts are measured and the
//           stretch moves a share `adaptation` of the way towards them, so the gain changes
//           slowly and a single hot object does not make the scene flicker;
// fixed:    as adaptive for the first `freeze_after_frames` frames, then frozen, since feature
//           tracking needs brightness constancy;
// manual:   the stretch is [manual_low, manual_high] counts, from parameters.
// 8-bit input passes through unchanged in every mode.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::pipeline {

enum class GainMode { kAdaptive, kFixed, kManual };

/// "adaptive", "fixed" or "manual": the names of the gain_mode parameter.
const char* toString(GainMode mode);
/// The inverse of toString; throws InvalidParameter naming the text and the accepted names.
GainMode gainModeFromString(const std::string& text);

struct GainControlParams {
  GainMode mode = GainMode::kAdaptive;
  double low_percentile = 1.0;    ///< in [0, 50)
  double high_percentile = 99.0;  ///< in (50, 100]
  double adaptation = 0.1;        ///< share of the way to the new stretch per frame, in (0, 1]
  int freeze_after_frames = 30;   ///< fixed mode
  double manual_low = 0, manual_high = 65535;  ///< manual mode, counts
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class GainControl {
 public:
  explicit GainControl(const GainControlParams& params = {});

  /// CV_8UC1 in: copied through; CV_16UC1 in: stretched to CV_8UC1. Throws InvalidInput for
  /// anything else.
  void apply(const cv::Mat& image, cv::Mat& image8);

  void reset();  ///< forget the stretch (e.g. after a camera restart)
  const GainControlParams& params() const { return params_; }
  void setParams(const GainControlParams& params);
  double low() const { return low_; }  ///< current stretch, counts
  double high() const { return high_; }

 private:
  void measure(const cv::Mat& image16, double* low, double* high);

  GainControlParams params_;
  double low_ = 0, high_ = 0;
  int frames_ = 0;
  std::vector<int> histogram_;
};

}  // namespace ir_terrain::pipeline
