#include <gtest/gtest.h>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/pipeline/gain_control.h"

namespace ir_terrain::pipeline {
namespace {

// A 16-bit thermal-like frame: counts in a narrow band around `base`, a ramp across it.
cv::Mat thermalFrame(int base, int span) {
  cv::Mat frame(100, 200, CV_16UC1);
  for (int r = 0; r < frame.rows; ++r) {
    for (int c = 0; c < frame.cols; ++c) {
      frame.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(base + span * c / frame.cols);
    }
  }
  return frame;
}

TEST(GainControl, StretchesTheNarrowBandNotDividesBy256) {
  GainControl gain;
  cv::Mat out;
  gain.apply(thermalFrame(7400, 2000), out);
  ASSERT_EQ(out.type(), CV_8UC1);
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  // Dividing by 256 would give 28..36; the percentile stretch uses the whole 8-bit range.
  EXPECT_LE(lo, 5);
  EXPECT_GE(hi, 250);
  EXPECT_NEAR(gain.low(), 7400 + 0.01 * 2000, 25);
  EXPECT_NEAR(gain.high(), 7400 + 0.99 * 2000, 25);
}

TEST(GainControl, AdaptsSlowlyAndFreezesInFixedMode) {
  GainControlParams p;
  p.adaptation = 0.1;
  GainControl adaptive(p);
  cv::Mat out;
  adaptive.apply(thermalFrame(7400, 2000), out);
  const double low0 = adaptive.low();
  adaptive.apply(thermalFrame(8400, 2000), out);  // the scene warms by 1000 counts at once
  EXPECT_NEAR(adaptive.low() - low0, 100, 5);     // a tenth of the way per frame
  for (int i = 0; i < 60; ++i) adaptive.apply(thermalFrame(8400, 2000), out);
  EXPECT_NEAR(adaptive.low(), 8400, 5);  // the 1st percentile of the warmer frame

  p.mode = GainMode::kFixed;
  p.freeze_after_frames = 3;
  GainControl fixed(p);
  for (int i = 0; i < 3; ++i) fixed.apply(thermalFrame(7400, 2000), out);
  const double frozen_low = fixed.low(), frozen_high = fixed.high();
  fixed.apply(thermalFrame(8400, 2000), out);
  EXPECT_EQ(fixed.low(), frozen_low);
  EXPECT_EQ(fixed.high(), frozen_high);

  p.mode = GainMode::kManual;
  p.manual_low = 7000;
  p.manual_high = 8000;
  GainControl manual(p);
  manual.apply(thermalFrame(7500, 10), out);
  EXPECT_NEAR(out.at<std::uint8_t>(0, 0), 127, 2);
}

TEST(GainControl, PassesEightBitThroughAndRefusesOtherTypes) {
  GainControl gain;
  cv::Mat in(10, 10, CV_8UC1, cv::Scalar(77)), out;
  gain.apply(in, out);
  EXPECT_EQ(cv::norm(in, out, cv::NORM_INF), 0.0);
  EXPECT_THROW(gain.apply(cv::Mat(), out), common::InvalidInput);
  EXPECT_THROW(gain.apply(cv::Mat(4, 4, CV_32FC1), out), common::InvalidInput);
  EXPECT_THROW(gainModeFromString("auto"), common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::pipeline
