#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include <opencv2/core.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/evaluation/detector_evaluation.h"

namespace ir_terrain::offline::evaluation {
namespace {

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(DetectorEvaluation, LoadHomographyBothFormats) {
  const std::string txt = writeTemp("h_plain.txt", "1 0 5\n0 2 -3\n0 0 1\n");
  const cv::Matx33d H = loadHomography(txt);
  EXPECT_DOUBLE_EQ(H(0, 2), 5.0);
  EXPECT_DOUBLE_EQ(H(1, 1), 2.0);
  const std::string xml =
      writeTemp("h.xml",
                "<?xml version=\"1.0\"?>\n<opencv_storage>\n<H13 type_id=\"opencv-matrix\">"
                "<rows>3</rows><cols>3</cols><dt>d</dt><data>1 2 3 4 5 6 7 8 9</data></H13>\n"
                "</opencv_storage>\n");
  const cv::Matx33d G = loadHomography(xml);
  EXPECT_DOUBLE_EQ(G(2, 0), 7.0);
}

TEST(DetectorEvaluation, LoadHomographyErrorsNameTheFile) {
  for (const std::string& path :
       {testing::TempDir() + "/does_not_exist.txt", writeTemp("h_short.txt", "1 2 3\n"),
        writeTemp("h_text.txt", "1 2 3 4 five 6 7 8 9"), writeTemp("h_empty.txt", "  \n")}) {
    try {
      loadHomography(path);
      FAIL() << path;
    } catch (const common::FileFormatError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

TEST(DetectorEvaluation, RepeatabilityIsOneToOneOverTheOverlap) {
  const cv::Matx33d shift(1, 0, 10, 0, 1, 0, 0, 0, 1);
  std::vector<cv::KeyPoint> a = {cv::KeyPoint(5, 5, 9), cv::KeyPoint(50, 50, 9),
                                 cv::KeyPoint(51, 50, 9),
                                 cv::KeyPoint(95, 50, 9)};  // the last maps outside image 2
  std::vector<cv::KeyPoint> b = {cv::KeyPoint(15, 5, 9), cv::KeyPoint(61, 51, 9),
                                 cv::KeyPoint(3, 3, 9)};
  const RepeatabilityResult r = repeatability(a, b, shift, {100, 100}, {100, 100}, 2.5);
  EXPECT_EQ(r.points1_in_overlap, 3);
  EXPECT_EQ(r.points2_in_overlap, 2);  // (3, 3) maps to x = -7, outside image 1
  EXPECT_EQ(r.correspondences, 2);     // (50,50) and (51,50) compete for (61,51)
  EXPECT_DOUBLE_EQ(r.repeatability, 1.0);
  EXPECT_THROW(repeatability(a, b, shift, {100, 100}, {100, 100}, 0.0), common::InvalidParameter);
}

TEST(DetectorEvaluation, MatchingAndPrecision) {
  cv::Mat d1 = (cv::Mat_<float>(3, 2) << 0, 0, 1, 0, 0.5f, 0.01f);
  cv::Mat d2 = (cv::Mat_<float>(3, 2) << 0.05f, 0, 1, 0.02f, 0.5f, 0.5f);
  const auto all = matchDescriptors(d1, d2, 10.f, 1.f);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].trainIdx, 0);
  EXPECT_EQ(all[1].trainIdx, 1);
  const auto ratio = matchDescriptors(d1, d2, 10.f, 0.8f);
  EXPECT_EQ(ratio.size(), 2u);  // row 2: 0.45 vs 0.49, ratio 0.92 > 0.8
  EXPECT_EQ(all[2].trainIdx, 0);
  const auto close = matchDescriptors(d1, d2, 0.1f, 0.f);
  EXPECT_EQ(close.size(), 2u);
  const std::vector<cv::KeyPoint> k1 = {cv::KeyPoint(0, 0, 9), cv::KeyPoint(10, 10, 9),
                                        cv::KeyPoint(20, 20, 9)};
  const std::vector<cv::KeyPoint> k2 = {cv::KeyPoint(1, 1, 9), cv::KeyPoint(30, 30, 9),
                                        cv::KeyPoint(20, 22, 9)};
  const PrecisionResult p = matchingPrecision(k1, k2, all, cv::Matx33d::eye(), 3.0);
  EXPECT_EQ(p.matches, 3);
  EXPECT_EQ(p.correct, 1);  // only 0 -> 0 lands within 3 px
  EXPECT_THROW(matchDescriptors(d1, cv::Mat(2, 3, CV_32F, cv::Scalar(0))), common::InvalidInput);
  EXPECT_THROW(matchingPrecision(k1, k2, {cv::DMatch(0, 7, 0.f)}, cv::Matx33d::eye()),
               common::InvalidInput);
}

TEST(DetectorEvaluation, SameClassMatchingRejectsOppositeSign) {
  // Query 0 is closest to train 0, but of the opposite Laplacian sign: it must go to train 1.
  // Query 1 (class 0) has no train row of its class.
  cv::Mat d1 = (cv::Mat_<float>(2, 2) << 0, 0, 1, 1);
  cv::Mat d2 = (cv::Mat_<float>(2, 2) << 0.01f, 0, 0.5f, 0);
  std::vector<cv::KeyPoint> k1 = {cv::KeyPoint(0, 0, 9), cv::KeyPoint(5, 5, 9)};
  std::vector<cv::KeyPoint> k2 = {cv::KeyPoint(0, 0, 9), cv::KeyPoint(9, 9, 9)};
  k1[0].class_id = 1;
  k1[1].class_id = 0;
  k2[0].class_id = -1;
  k2[1].class_id = 1;
  const auto plain = matchDescriptors(d1, d2, 10.f, 1.f);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[0].trainIdx, 0);
  const auto same = matchDescriptorsSameClass(d1, k1, d2, k2, 10.f, 1.f);
  ASSERT_EQ(same.size(), 1u);
  EXPECT_EQ(same[0].queryIdx, 0);
  EXPECT_EQ(same[0].trainIdx, 1);
  // With the ratio test and a single candidate of the right sign, the test is skipped.
  EXPECT_EQ(matchDescriptorsSameClass(d1, k1, d2, k2, 10.f, 0.8f).size(), 1u);
  EXPECT_THROW(matchDescriptorsSameClass(d1, {k1[0]}, d2, k2), common::InvalidInput);
}

}  // namespace
}  // namespace ir_terrain::offline::evaluation
