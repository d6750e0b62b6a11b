#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/features/usurf_descriptor.h"

namespace ir_terrain::features {
namespace {

cv::Mat describe(const cv::Mat& img, const std::vector<cv::KeyPoint>& kps, int subregions) {
  IntegralImage ii;
  ii.compute(img);
  USurfDescriptorParams p;
  p.subregions = subregions;
  USurfDescriptor d(p);
  cv::Mat desc;
  d.describe(ii, kps, desc);
  return desc;
}

// Image with values f(x, y) rounded to 8 bits.
template <typename F>
cv::Mat makeImage(cv::Size size, F f) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(f(x, y));
  return img;
}

const std::vector<cv::KeyPoint> kCentre = {
    cv::KeyPoint(100.f, 100.f, 15.f)};  // s = 2, window 40 px

TEST(USurfDescriptor, SizeAndUnitNorm) {
  cv::Mat noise(200, 200, CV_8UC1);
  cv::randu(noise, 0, 256);
  for (const int n : {3, 4}) {
    const cv::Mat d = describe(noise, kCentre, n);
    ASSERT_EQ(d.type(), CV_32F);
    EXPECT_EQ(d.cols, 4 * n * n);
    EXPECT_NEAR(cv::norm(d.row(0)), 1.0, 1e-5);
  }
}

TEST(USurfDescriptor, InvariantToBrightnessOffsetAndContrastGain) {
  cv::Mat noise(200, 200, CV_8UC1), img;
  cv::randu(noise, 0, 256);
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 1.5);
  cv::normalize(img, img, 40, 120, cv::NORM_MINMAX);
  const std::vector<cv::KeyPoint> kps = {cv::KeyPoint(100.f, 100.f, 15.f),
                                         cv::KeyPoint(60.3f, 131.8f, 27.f),
                                         cv::KeyPoint(150.f, 40.f, 9.f)};
  for (const int n : {3, 4}) {
    const cv::Mat ref = describe(img, kps, n);
    const cv::Mat brighter = describe(img + 30, kps, n);
    const cv::Mat contrast = describe(img * 2 + 10, kps, n);
    EXPECT_LT(cv::norm(ref, brighter, cv::NORM_INF), 1e-4);
    EXPECT_LT(cv::norm(ref, contrast, cv::NORM_INF), 1e-4);
  }
}

TEST(USurfDescriptor, LayoutMatchesHeader) {
  for (const int n : {3, 4}) {
    // Horizontal ramp: dx > 0 everywhere, dy = 0: {+, 0, = dx, 0} in every subregion.
    const cv::Mat hramp =
        describe(makeImage({200, 200}, [](int x, int) { return 20 + x; }), kCentre, n);
    // Vertical ramp: the reverse.
    const cv::Mat vramp =
        describe(makeImage({200, 200}, [](int, int y) { return 20 + y; }), kCentre, n);
    for (int cell = 0; cell < n * n; ++cell) {
      const float* h = hramp.ptr<float>(0) + 4 * cell;
      EXPECT_GT(h[0], 0.01f);
      EXPECT_NEAR(h[1], 0.0f, 1e-6);
      EXPECT_NEAR(h[2], h[0], 1e-6);
      EXPECT_NEAR(h[3], 0.0f, 1e-6);
      const float* v = vramp.ptr<float>(0) + 4 * cell;
      EXPECT_NEAR(v[0], 0.0f, 1e-6);
      EXPECT_GT(v[1], 0.01f) << "dy > 0 when intensity increases down the rows";
      EXPECT_NEAR(v[2], 0.0f, 1e-6);
      EXPECT_NEAR(v[3], v[1], 1e-6);
    }
    // Parabola (valley at the keypoint): column 0 (left) has sum dx < 0, column n-1 > 0; rows
    // likewise for dy, which checks the row-major order of subregions.
    const cv::Mat px =
        describe(makeImage({200, 200}, [](int x, int) { return 20 + 0.1 * (x - 100) * (x - 100); }),
                 kCentre, n);
    const cv::Mat py =
        describe(makeImage({200, 200}, [](int, int y) { return 20 + 0.1 * (y - 100) * (y - 100); }),
                 kCentre, n);
    for (int r = 0; r < n; ++r) {
      EXPECT_LT(px.at<float>(0, 4 * (r * n + 0)), 0.0f);
      EXPECT_GT(px.at<float>(0, 4 * (r * n + n - 1)), 0.0f);
      EXPECT_LT(py.at<float>(0, 4 * (0 * n + r) + 1), 0.0f);
      EXPECT_GT(py.at<float>(0, 4 * ((n - 1) * n + r) + 1), 0.0f);
    }
  }
}

TEST(USurfDescriptor, BorderKeypointsKeepRowsOneToOne) {
  cv::Mat noise(80, 90, CV_8UC1);
  cv::randu(noise, 0, 256);
  const std::vector<cv::KeyPoint> kps = {cv::KeyPoint(1.f, 1.f, 30.f),
                                         cv::KeyPoint(89.f, 79.f, 60.f),
                                         cv::KeyPoint(45.f, 40.f, 500.f)};
  const cv::Mat d = describe(noise, kps, 3);
  ASSERT_EQ(d.rows, 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cv::norm(d.row(i)), 1.0, 1e-5);
  const cv::Mat flat = describe(cv::Mat(80, 90, CV_8UC1, cv::Scalar(7)), kps, 4);
  EXPECT_EQ(cv::norm(flat), 0.0);
  EXPECT_EQ(describe(noise, {}, 3).rows, 0);
}

TEST(USurfDescriptor, ReusesOutputBuffer) {
  cv::Mat noise(100, 100, CV_8UC1);
  cv::randu(noise, 0, 256);
  IntegralImage ii;
  ii.compute(noise);
  USurfDescriptor d;
  std::vector<cv::KeyPoint> kps(50, cv::KeyPoint(50.f, 50.f, 12.f));
  cv::Mat desc;
  d.describe(ii, kps, desc);
  const uchar* data = desc.data;
  kps.resize(20);
  d.describe(ii, kps, desc);
  EXPECT_EQ(desc.rows, 20);
  kps.resize(50, cv::KeyPoint(50.f, 50.f, 12.f));
  d.describe(ii, kps, desc);
  EXPECT_EQ(desc.rows, 50);
  EXPECT_EQ(desc.data, data);
}

TEST(USurfDescriptor, InvalidSubregions) {
  USurfDescriptorParams p;
  p.subregions = 5;
  try {
    USurfDescriptor d(p);
    FAIL();
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("USurfDescriptorParams.subregions = 5"),
              std::string::npos);
  }
}

TEST(USurf, PipelineEdgeCases) {
  USurfParams p;
  p.detector.hessian_threshold = 1e-4f;
  USurf usurf(p);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  usurf.detectAndDescribe(cv::Mat(64, 64, CV_8UC1, cv::Scalar(90)), kps, desc);
  EXPECT_TRUE(kps.empty());
  EXPECT_EQ(desc.rows, 0);
  usurf.detectAndDescribe(cv::Mat(10, 12, CV_16UC1, cv::Scalar(9000)), kps, desc);
  EXPECT_TRUE(kps.empty());
  EXPECT_THROW(usurf.detectAndDescribe(cv::Mat(), kps, desc), common::InvalidInput);
  EXPECT_THROW(usurf.detectAndDescribe(cv::Mat(20, 20, CV_32FC1, cv::Scalar(0)), kps, desc),
               common::InvalidInput);
  cv::Mat noise(120, 140, CV_8UC3);
  cv::randu(noise, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  usurf.detectAndDescribe(noise, kps, desc);
  EXPECT_FALSE(kps.empty());
  EXPECT_EQ(desc.rows, static_cast<int>(kps.size()));
  EXPECT_EQ(desc.cols, usurf.descriptorSize());
  USurfParams bad;
  bad.selection.cell_size_px = 0;
  EXPECT_THROW(USurf{bad}, common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::features
