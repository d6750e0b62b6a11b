#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/fast_hessian.h"
#include "ir_terrain/features/surf_scale.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/evaluation/detector_evaluation.h"

namespace ir_terrain::features {
namespace {

// 8-bit image of a bright Gaussian blob of standard deviation sigma centred at (cx, cy).
cv::Mat gaussianBlob(cv::Size size, double cx, double cy, double sigma) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      img.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(30.0 + 200.0 * std::exp(-r2 / (2 * sigma * sigma)));
    }
  return img;
}

// Smooth random texture (blurred noise), deterministic.
cv::Mat texture(cv::Size size, int seed = 1) {
  cv::Mat noise(size, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 2.0);
  cv::normalize(img, img, 0, 255, cv::NORM_MINMAX);
  return img;
}

std::vector<cv::KeyPoint> detect(const cv::Mat& img, const FastHessianParams& p) {
  IntegralImage ii;
  ii.compute(img);
  FastHessianDetector det(p);
  std::vector<cv::KeyPoint> kps;
  det.detect(ii, kps);
  return kps;
}

const cv::KeyPoint& strongest(const std::vector<cv::KeyPoint>& kps) {
  return *std::max_element(
      kps.begin(), kps.end(),
      [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response < b.response; });
}

TEST(FastHessian, FilterSizesFollowBay) {
  const int expected[3][4] = {{9, 15, 21, 27}, {15, 27, 39, 51}, {27, 51, 75, 99}};
  for (int o = 0; o < 3; ++o)
    for (int l = 0; l < 4; ++l) EXPECT_EQ(FastHessianDetector::filterSize(o, l), expected[o][l]);
}

TEST(FastHessian, GaussianBlobCentreAndScale) {
  // Blobs of sigma 3.2 and 5 are found at L of about 18 and 28 (octave 0 layers 15-21, octaves
  // 0/1 layers 27).
  for (const double sigma : {3.2, 5.0}) {
    for (const int step : {1, 2}) {
      const double cx = 100.37, cy = 90.71;
      FastHessianParams p;
      p.hessian_threshold = 1e-4f;
      p.initial_sampling_step = step;
      const auto kps = detect(gaussianBlob({200, 180}, cx, cy, sigma), p);
      ASSERT_FALSE(kps.empty()) << "sigma " << sigma;
      const cv::KeyPoint& kp = strongest(kps);
      // Default step 1: 0.1 px. Step 2 (Bay's original sampling) is coarser: 0.2 px.
      const double tol = step == 1 ? 0.1 : 0.2;
      EXPECT_NEAR(kp.pt.x, cx, tol) << "sigma " << sigma << " step " << step;
      EXPECT_NEAR(kp.pt.y, cy, tol) << "sigma " << sigma << " step " << step;
      // s = 1.2 L / 9 is about 0.75 sigma for a Gaussian blob (see fast_hessian.h).
      const double s = surfScaleOfFilterSize<double>(kp.size);
      EXPECT_NEAR(s / sigma, 0.75, 0.1) << "sigma " << sigma << " step " << step << " s " << s;
      EXPECT_EQ(kp.class_id, -1) << "bright blob has a negative Laplacian";
      EXPECT_EQ(kp.angle, -1.0f);
    }
  }
}

TEST(FastHessian, DarkBlobHasPositiveLaplacian) {
  cv::Mat img = 255 - gaussianBlob({120, 120}, 60, 60, 4.0);
  FastHessianParams p;
  p.hessian_threshold = 1e-4f;
  const auto kps = detect(img, p);
  ASSERT_FALSE(kps.empty());
  EXPECT_EQ(strongest(kps).class_id, 1);
}

TEST(FastHessian, ConstantAndTinyImagesGiveNoPoints) {
  FastHessianParams p;
  p.hessian_threshold = 0.0f;
  EXPECT_TRUE(detect(cv::Mat(100, 100, CV_8UC1, cv::Scalar(128)), p).empty());
  for (const cv::Size size :
       {cv::Size(1, 1), cv::Size(5, 40), cv::Size(20, 20), cv::Size(30, 29)}) {
    EXPECT_NO_THROW(detect(texture(size), p)) << size;
    // And what they give: no point (the filters of the first octave and the non-maximum
    // suppression around them do not fit; 30x29 neither, measured), not points read from
    // outside the image.
    const std::vector<cv::KeyPoint> kps = detect(texture(size), p);
    EXPECT_TRUE(kps.empty()) << size << ": " << kps.size() << " points, the first at "
                             << (kps.empty() ? cv::Point2f() : kps.front().pt);
  }
  EXPECT_TRUE(detect(texture({20, 20}), p).empty());  // largest first-octave filter is 27
  IntegralImage empty;
  FastHessianDetector det(p);
  std::vector<cv::KeyPoint> kps(3);
  det.detect(empty, kps);
  EXPECT_TRUE(kps.empty());
}

TEST(FastHessian, SmallImageUsesFewerOctaves) {
  FastHessianParams p;
  p.hessian_threshold = 1e-4f;
  const auto kps = detect(texture({60, 60}), p);
  EXPECT_FALSE(kps.empty());
  for (const auto& kp : kps) EXPECT_LT(kp.octave, 2);
}

TEST(FastHessian, SixteenBitTimes257GivesSamePoints) {
  const cv::Mat img8 = texture({160, 120});
  cv::Mat img16;
  img8.convertTo(img16, CV_16U, 257.0);
  FastHessianParams p;
  p.hessian_threshold = 5e-4f;
  const auto a = detect(img8, p), b = detect(img16, p);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].pt.x, b[i].pt.x, 1e-3);
    EXPECT_NEAR(a[i].pt.y, b[i].pt.y, 1e-3);
    EXPECT_NEAR(a[i].size, b[i].size, 1e-3);
    EXPECT_EQ(a[i].class_id, b[i].class_id);
  }
}

TEST(FastHessian, ScaledAndShiftedCopyGivesCorrespondingPoints) {
  const cv::Mat img = texture({400, 320}, 3);
  // x2 = 0.75 x1 + 20.3, y2 = 0.75 y1 + 11.6
  const cv::Matx23d A(0.75, 0, 20.3, 0, 0.75, 11.6);
  cv::Mat warped;
  cv::warpAffine(img, warped, A, img.size(), cv::INTER_AREA);
  FastHessianParams p;
  p.hessian_threshold = 2e-4f;
  const auto k1 = detect(img, p), k2 = detect(warped, p);
  ASSERT_GT(k1.size(), 100u);
  const cv::Matx33d H(0.75, 0, 20.3, 0, 0.75, 11.6, 0, 0, 1);
  const offline::evaluation::RepeatabilityResult r =
      offline::evaluation::repeatability(k1, k2, H, img.size(), warped.size(), 2.5);
  EXPECT_GE(r.repeatability, 0.5) << r.correspondences << " of " << r.points1_in_overlap << "/"
                                  << r.points2_in_overlap;
}

TEST(FastHessian, InvalidParametersNameTheField) {
  FastHessianParams p;
  p.octaves = 0;
  try {
    FastHessianDetector det(p);
    FAIL();
  } catch (const common::InvalidParameter& e) {
    EXPECT_STREQ(e.what(), "FastHessianParams.octaves = 0: must be in [1, 6]");
  }
  p = FastHessianParams();
  p.layers_per_octave = 2;
  EXPECT_THROW(FastHessianDetector{p}, common::InvalidParameter);
  p = FastHessianParams();
  p.initial_sampling_step = 0;
  EXPECT_THROW(FastHessianDetector{p}, common::InvalidParameter);
  p = FastHessianParams();
  p.hessian_threshold = -1.0f;
  EXPECT_THROW(FastHessianDetector{p}, common::InvalidParameter);
  p.hessian_threshold = std::nanf("");
  EXPECT_THROW(FastHessianDetector{p}, common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::features
