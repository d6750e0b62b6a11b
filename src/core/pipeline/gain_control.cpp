#include "ir_terrain/pipeline/gain_control.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::pipeline {

namespace {

constexpr common::NameTable<GainMode, 3> kGainModeNames = {{
    {GainMode::kAdaptive, "adaptive"},
    {GainMode::kFixed, "fixed"},
    {GainMode::kManual, "manual"},
}};

}  // namespace

const char* toString(GainMode mode) {
  return common::nameOf(kGainModeNames, mode);
}

GainMode gainModeFromString(const std::string& text) {
  if (const auto mode = common::findNamed(kGainModeNames, text)) return *mode;
  common::failParameter("GainControlParams.mode", "'" + text + "'",
                        "must be " + common::listOfNames(kGainModeNames));
}

void GainControlParams::validate() const {
  const char* owner = "GainControlParams";
  common::requireParameter(low_percentile >= 0 && low_percentile < 50, owner, "low_percentile",
                           low_percentile, "must be in [0, 50)");
  common::requireParameter(high_percentile > 50 && high_percentile <= 100, owner, "high_percentile",
                           high_percentile, "must be in (50, 100]");
  common::requireParameter(adaptation > 0 && adaptation <= 1, owner, "adaptation", adaptation,
                           "must be in (0, 1]");
  common::requireParameter(freeze_after_frames >= 1, owner, "freeze_after_frames",
                           freeze_after_frames, "must be >= 1");
  common::requireParameter(manual_low >= 0 && manual_high <= 65535 && manual_high > manual_low,
                           owner, "manual_high", manual_high,
                           "must exceed manual_low, within 0-65535");
}

GainControl::GainControl(const GainControlParams& params) {
  setParams(params);
}

void GainControl::setParams(const GainControlParams& params) {
  params.validate();
  const bool mode_changed = params.mode != params_.mode;
  params_ = params;
  if (mode_changed) frames_ = 0;
}

void GainControl::reset() {
  frames_ = 0;
  low_ = high_ = 0;
}

void GainControl::measure(const cv::Mat& image, double* low, double* high) {
  // A histogram of every second pixel of every second row: exact enough for percentiles and a
  // quarter of the work.
  histogram_.assign(65536, 0);
  int n = 0;
  for (int r = 0; r < image.rows; r += 2) {
    const auto* row = image.ptr<std::uint16_t>(r);
    for (int c = 0; c < image.cols; c += 2) ++histogram_[row[c]];
    n += (image.cols + 1) / 2;
  }
  const auto lo_rank = static_cast<long>(std::floor(params_.low_percentile / 100.0 * (n - 1)));
  const auto hi_rank = static_cast<long>(std::ceil(params_.high_percentile / 100.0 * (n - 1)));
  // The smallest count whose cumulative frequency passes each rank.
  long cumulative = 0;
  int lo = -1, hi = 65535;
  for (int v = 0; v < 65536; ++v) {
    cumulative += histogram_[v];
    if (lo < 0 && cumulative > lo_rank) lo = v;
    if (cumulative > hi_rank) {
      hi = v;
      break;
    }
  }
  *low = std::max(lo, 0);
  *high = hi;
}

void GainControl::apply(const cv::Mat& image, cv::Mat& image8) {
  if (image.empty()) throw common::InvalidInput("gain control: empty image");
  if (image.type() == CV_8UC1) {
    image.copyTo(image8);
    return;
  }
  if (image.type() != CV_16UC1) {
    throw common::InvalidInput("gain control: expected an 8- or 16-bit single-channel image");
  }
  if (params_.mode == GainMode::kManual) {
    low_ = params_.manual_low;
    high_ = params_.manual_high;
  } else if (params_.mode == GainMode::kAdaptive || frames_ < params_.freeze_after_frames) {
    double lo = 0, hi = 0;
    measure(image, &lo, &hi);
    if (frames_ == 0) {
      low_ = lo;
      high_ = hi;
    } else {
      low_ += params_.adaptation * (lo - low_);
      high_ += params_.adaptation * (hi - high_);
    }
    ++frames_;
  }
  const double span = std::max(1.0, high_ - low_);
  image.convertTo(image8, CV_8U, 255.0 / span, -low_ * 255.0 / span);
}

}  // namespace ir_terrain::pipeline
