#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/integral_image.h"

namespace ir_terrain::features {
namespace {

double bruteForceSum(const cv::Mat& image, int x, int y, int w, int h, double scale) {
  double sum = 0.0;
  for (int r = std::max(0, y); r < std::min(image.rows, y + h); ++r)
    for (int c = std::max(0, x); c < std::min(image.cols, x + w); ++c)
      sum += image.depth() == CV_8U ? image.at<uint8_t>(r, c) : image.at<uint16_t>(r, c);
  return sum * scale;
}

TEST(IntegralImage, BoxSumsMatchBruteForce8And16Bit) {
  cv::Mat img8(37, 53, CV_8UC1), img16(37, 53, CV_16UC1);
  cv::RNG rng(7);
  rng.fill(img8, cv::RNG::UNIFORM, 0, 256);
  rng.fill(img16, cv::RNG::UNIFORM, 0, 65536);
  IntegralImage ii8, ii16;
  ii8.compute(img8);
  ii16.compute(img16);
  EXPECT_EQ(ii8.storage(), IntegralImage::Storage::kUInt32);
  EXPECT_EQ(ii16.storage(), IntegralImage::Storage::kInt64);
  const int boxes[][4] = {
      {0, 0, 53, 37}, {3, 5, 7, 9}, {-4, -2, 10, 10}, {50, 30, 10, 10}, {10, 10, 0, 5}};
  for (const auto& b : boxes) {
    EXPECT_NEAR(ii8.boxSum(b[0], b[1], b[2], b[3]),
                bruteForceSum(img8, b[0], b[1], b[2], b[3], 1.0 / 255), 1e-9);
    EXPECT_NEAR(ii16.boxSum(b[0], b[1], b[2], b[3]),
                bruteForceSum(img16, b[0], b[1], b[2], b[3], 1.0 / 65535), 1e-9);
  }
}

TEST(IntegralImage, SixteenBitTimes257EqualsEightBit) {
  cv::Mat img8(20, 30, CV_8UC1), img16;
  cv::randu(img8, 0, 256);
  img8.convertTo(img16, CV_16U, 257.0);
  IntegralImage a, b;
  a.compute(img8);
  b.compute(img16);
  EXPECT_NEAR(a.boxSum(2, 3, 11, 13), b.boxSum(2, 3, 11, 13), 1e-9);
}

TEST(IntegralImage, AcceptsColourAndRoi) {
  cv::Mat bgr(16, 16, CV_8UC3, cv::Scalar(10, 20, 30)), gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  IntegralImage ii;
  ii.compute(bgr);
  EXPECT_NEAR(ii.boxSum(0, 0, 16, 16), 256.0 * gray.at<uint8_t>(0, 0) / 255.0, 1e-9);
  cv::Mat big(40, 40, CV_8UC1, cv::Scalar(0));
  big(cv::Rect(10, 10, 5, 5)).setTo(255);
  ii.compute(big(cv::Rect(8, 8, 10, 10)));
  EXPECT_EQ(ii.width(), 10);
  EXPECT_NEAR(ii.boxSum(0, 0, 10, 10), 25.0, 1e-9);
}

TEST(IntegralImage, RejectsEmptyAndOtherTypes) {
  IntegralImage ii;
  EXPECT_THROW(ii.compute(cv::Mat()), common::InvalidInput);
  try {
    ii.compute(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0)));
    FAIL() << "CV_32FC1 accepted";
  } catch (const common::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("CV_32FC1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ii.compute(cv::Mat(4, 4, CV_8UC4, cv::Scalar(0))), common::InvalidInput);
  EXPECT_THROW(ii.compute(cv::Mat(4, 4, CV_16SC1, cv::Scalar(0))), common::InvalidInput);
}

}  // namespace
}  // namespace ir_terrain::features
