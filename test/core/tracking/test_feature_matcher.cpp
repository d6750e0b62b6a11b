#include <gtest/gtest.h>

#include <limits>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/tracking/feature_matcher.h"

namespace ir_terrain::tracking {
namespace {

cv::Mat texturedImage(int w, int h, int seed) {
  cv::Mat noise(h / 4, w / 4, CV_8UC1);
  cv::RNG(seed).fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat image;
  cv::resize(noise, image, {w, h}, 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(image, image, {0, 0}, 1.0);
  return image;
}

TEST(FeatureMatcher, FindsThePlantedMatchesOnAShiftedFrame) {
  const cv::Mat a = texturedImage(320, 256, 4);
  const cv::Point2f shift(7.0f, -4.0f);
  cv::Mat b;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, shift.x, 0, 1, shift.y);
  cv::warpAffine(a, b, M, a.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  features::USurfParams p;
  p.detector.hessian_threshold = 0.0005f;
  features::USurf usurf(p);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  usurf.detectAndDescribe(a, ka, da);
  usurf.detectAndDescribe(b, kb, db);
  ASSERT_GT(ka.size(), 50u);
  std::vector<cv::Point2f> predicted;
  std::vector<int> classes;
  for (const auto& k : ka) {
    predicted.push_back(k.pt);  // no prediction yet: the previous position
    classes.push_back(k.class_id);
  }
  FeatureMatcher matcher(MatchingParams{12.0, 0.35, true});
  std::vector<int> match_of;
  matcher.match(predicted, da, classes, kb, db, match_of);
  // Judged away from the border, where the warp's reflection makes new content.
  auto inside = [&](const cv::Point2f& p) {
    return p.x > 30 && p.y > 30 && p.x < a.cols - 30 && p.y < a.rows - 30;
  };
  int matched = 0, correct = 0, matched_inside = 0;
  std::vector<int> used(ka.size(), 0);
  for (size_t i = 0; i < kb.size(); ++i) {
    if (match_of[i] < 0) continue;
    ++matched;
    ++used[match_of[i]];
    if (!inside(kb[i].pt)) continue;
    ++matched_inside;
    const cv::Point2f d = kb[i].pt - ka[match_of[i]].pt - shift;
    correct += std::hypot(d.x, d.y) < 1.5;
  }
  EXPECT_GT(matched, static_cast<int>(0.5 * std::min(ka.size(), kb.size())));
  // Measured: 124 of 139 (89 %); the rest pair similar blobs of this noise texture.
  EXPECT_GT(correct, 0.85 * matched_inside);
  // Mutual: no previous feature is taken twice.
  EXPECT_EQ(*std::max_element(used.begin(), used.end()), 1);

  // With the shift predicted, a search radius smaller than the shift still finds them; without
  // the prediction it cannot.
  for (auto& q : predicted) q += shift;
  FeatureMatcher tight(MatchingParams{3.0, 0.35, true});
  tight.match(predicted, da, classes, kb, db, match_of);
  const int with_prediction = static_cast<int>(
      std::count_if(match_of.begin(), match_of.end(), [](int j) { return j >= 0; }));
  for (auto& q : predicted) q -= shift;
  tight.match(predicted, da, classes, kb, db, match_of);
  const int without_prediction = static_cast<int>(
      std::count_if(match_of.begin(), match_of.end(), [](int j) { return j >= 0; }));
  EXPECT_GT(with_prediction, static_cast<int>(0.8 * matched));
  EXPECT_LT(without_prediction, 0.05 * matched);  // only chance neighbours within 3 px
}

TEST(FeatureMatcher, RespectsLaplacianSignAndRefusesBadInput) {
  std::vector<cv::KeyPoint> current = {cv::KeyPoint(10, 10, 9, -1, 1, 0, 1)};
  cv::Mat d = cv::Mat::zeros(1, 36, CV_32F);
  d.at<float>(0, 0) = 1;
  FeatureMatcher matcher;
  std::vector<int> match_of;
  matcher.match({{10, 10}}, d, {-1}, current, d, match_of);
  EXPECT_EQ(match_of[0], -1);  // same place, same descriptor, other sign
  matcher.match({{10, 10}}, d, {1}, current, d, match_of);
  EXPECT_EQ(match_of[0], 0);
  EXPECT_THROW(matcher.match({{10, 10}, {5, 5}}, d, {1}, current, d, match_of),
               common::InvalidInput);
  EXPECT_THROW(FeatureMatcher(MatchingParams{-1, 0.3, true}), common::InvalidParameter);
}

// Found by the sanitizer build (soak.test): a point projected by a bad pose lands ~1e9 px away,
// and the bucket grid, sized by the predictions' extent, asked for 31 GB. Predictions far off or
// not finite now match nothing and leave the grid the size of the frame.
TEST(FeatureMatcher, FarOffAndNonFinitePredictionsMatchNothing) {
  std::vector<cv::KeyPoint> current = {cv::KeyPoint(10, 10, 9, -1, 1, 0, 1),
                                       cv::KeyPoint(600, 500, 9, -1, 1, 0, 1)};
  cv::Mat d = cv::Mat::zeros(2, 36, CV_32F);
  d.at<float>(0, 0) = 1;
  d.at<float>(1, 1) = 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<cv::Point2f> predicted = {
      {3e9f, -2e9f}, {nan, 10}, {10, std::numeric_limits<float>::infinity()}, {601, 499}};
  cv::Mat previous = cv::Mat::zeros(4, 36, CV_32F);
  for (int j = 0; j < 3; ++j) previous.at<float>(j, 0) = 1;  // each would match current 0
  previous.at<float>(3, 1) = 1;
  FeatureMatcher matcher;
  std::vector<int> match_of;
  matcher.match(predicted, previous, {1, 1, 1, 1}, current, d, match_of);
  EXPECT_EQ(match_of, (std::vector<int>{-1, 3}));
}

}  // namespace
}  // namespace ir_terrain::tracking
