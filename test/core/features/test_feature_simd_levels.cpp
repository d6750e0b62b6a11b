// The detector and the descriptor at every SIMD level this machine runs give the same answers:
// the detector's keypoints exactly (its kernels round alike), the descriptor's values up to
// float rounding. 8-bit images use 32-bit integral tables, 16-bit ones 64-bit tables; the odd
// sizes leave rows that are not whole vectors.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "../common/simd_levels.h"
#include "ir_terrain/features/fast_hessian.h"
#include "ir_terrain/features/usurf_descriptor.h"

namespace ir_terrain::features {
namespace {

cv::Mat texture(cv::Size size, int depth, int seed) {
  cv::Mat noise(size, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 1.5);
  cv::normalize(img, img, 0, 255, cv::NORM_MINMAX);
  if (depth == CV_16U) img.convertTo(img, CV_16U, 257.0);
  return img;
}

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

Features detectAndDescribe(const cv::Mat& img, int subregions, common::SimdLevel level) {
  common::ScopedSimdLevel scoped(level);
  IntegralImage integral;
  integral.compute(img);
  FastHessianParams detector_params;
  detector_params.hessian_threshold = 2e-4f;
  FastHessianDetector detector(detector_params);
  Features f;
  detector.detect(integral, f.keypoints);
  USurfDescriptorParams descriptor_params;
  descriptor_params.subregions = subregions;
  USurfDescriptor descriptor(descriptor_params);
  descriptor.describe(integral, f.keypoints, f.descriptors);
  return f;
}

TEST(FeatureSimdLevels, EveryLevelGivesTheSameFeatures) {
  const std::vector<common::SimdLevel> levels = common::supportedSimdLevels();
  for (const int depth : {CV_8U, CV_16U}) {
    for (const cv::Size size : {cv::Size(157, 93), cv::Size(64, 37), cv::Size(321, 240)}) {
      const cv::Mat img = texture(size, depth, size.width);
      for (const int subregions : {3, 4}) {
        const Features first = detectAndDescribe(img, subregions, levels.front());
        ASSERT_FALSE(first.keypoints.empty());
        for (const common::SimdLevel level : levels) {
          SCOPED_TRACE(std::string(common::simdLevelName(level)) + " depth " +
                       std::to_string(depth) + " width " + std::to_string(size.width) +
                       " subregions " + std::to_string(subregions));
          const Features f = detectAndDescribe(img, subregions, level);
          ASSERT_EQ(f.keypoints.size(), first.keypoints.size());
          for (size_t i = 0; i < f.keypoints.size(); ++i) {
            EXPECT_EQ(f.keypoints[i].pt, first.keypoints[i].pt) << i;
            EXPECT_EQ(f.keypoints[i].size, first.keypoints[i].size) << i;
            EXPECT_EQ(f.keypoints[i].response, first.keypoints[i].response) << i;
            EXPECT_EQ(f.keypoints[i].class_id, first.keypoints[i].class_id) << i;
          }
          ASSERT_EQ(f.descriptors.size(), first.descriptors.size());
          EXPECT_LE(cv::norm(f.descriptors, first.descriptors, cv::NORM_INF), 1e-5);
        }
      }
    }
  }
}

// Keypoints at and beyond the borders (boxes clamped) and of many sizes; one keypoint; none.
TEST(FeatureSimdLevels, DescriptorAgreesAtBordersAndForFewKeypoints) {
  const std::vector<common::SimdLevel> levels = common::supportedSimdLevels();
  const cv::Mat img = texture({97, 61}, CV_8U, 3);
  std::vector<cv::KeyPoint> border;
  for (float size : {9.f, 15.f, 27.f, 51.f, 99.f})
    for (const cv::Point2f p : {cv::Point2f(0, 0), cv::Point2f(96, 60), cv::Point2f(-3, 30),
                                cv::Point2f(48, 70), cv::Point2f(48.3f, 30.7f)})
      border.emplace_back(p, size);
  for (const auto& keypoints :
       {border, std::vector<cv::KeyPoint>{border.back()}, std::vector<cv::KeyPoint>{}}) {
    for (const int subregions : {3, 4}) {
      IntegralImage integral;
      integral.compute(img);
      USurfDescriptorParams params;
      params.subregions = subregions;
      cv::Mat first;
      for (const common::SimdLevel level : levels) {
        SCOPED_TRACE(std::string(common::simdLevelName(level)) + " keypoints " +
                     std::to_string(keypoints.size()));
        common::ScopedSimdLevel scoped(level);
        USurfDescriptor descriptor(params);
        cv::Mat out;
        descriptor.describe(integral, keypoints, out);
        ASSERT_EQ(out.rows, static_cast<int>(keypoints.size()));
        if (first.empty()) first = out.clone();
        if (!keypoints.empty()) {
          EXPECT_LE(cv::norm(out, first, cv::NORM_INF), 1e-5);
        }
      }
    }
  }
}

}  // namespace
}  // namespace ir_terrain::features
