#include <gtest/gtest.h>

#include <cmath>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/segmentation/membership_segmenter.h"

namespace ir_terrain::segmentation {
namespace {

// Features on a jittered grid in `classes` vertical bands (the left third is class 1, the middle
// class 2, the right class 3 for the method's three), with noisy memberships.
void plantedFeatures(const cv::Size& size, int step, std::vector<cv::Point2f>& positions,
                     cv::Mat& memberships, int classes = 3) {
  cv::RNG rng(3);
  positions.clear();
  memberships.release();
  for (int y = step / 2; y < size.height; y += step) {
    for (int x = step / 2; x < size.width; x += step) {
      positions.emplace_back(x + rng.uniform(-3.f, 3.f), y + rng.uniform(-3.f, 3.f));
      const int cls = std::min(classes - 1, classes * x / size.width);
      cv::Mat m(1, classes, CV_32F);
      for (int c = 0; c < classes; ++c) {
        m.at<float>(0, c) = (c == cls ? 0.8f : 0.1f) + rng.uniform(0.f, 0.1f);
      }
      memberships.push_back(m);
    }
  }
}

TEST(MembershipSegmenter, GridFactorOneIsTheDirectFormula) {
  const cv::Size size(96, 64);
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(size, 11, positions, memberships);
  SegmentationParams p;
  p.radius_px = 15;
  p.sigma_px = 8;
  p.threshold = 0.2;
  p.grid_factor = 1;
  Segmentation fast, direct;
  MembershipSegmenter(p).segment(positions, memberships, size, fast);
  MembershipSegmenter::segmentDirect(positions, memberships, size, p, direct);
  EXPECT_LT(cv::norm(fast.confidence, direct.confidence, cv::NORM_INF), 1e-5);
  // Ties aside, labels are equal: count disagreements.
  EXPECT_LE(cv::countNonZero(fast.labels != direct.labels), 2);
}

TEST(MembershipSegmenter, CoarseGridAgreesWithTheDirectFormula) {
  const cv::Size size(160, 128);
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(size, 13, positions, memberships);
  SegmentationParams p;
  p.radius_px = 30;
  p.sigma_px = 15;
  p.threshold = 0.2;
  Segmentation direct;
  MembershipSegmenter::segmentDirect(positions, memberships, size, p, direct);
  // Bounds per grid step; measured on this scene: 0.0106 at grid 4, 0.0155 at grid 8.
  const std::vector<std::pair<int, double>> grids = {{2, 0.015}, {4, 0.015}, {8, 0.02}};
  for (const auto& [g, bound] : grids) {
    p.grid_factor = g;
    Segmentation fast;
    MembershipSegmenter(p).segment(positions, memberships, size, fast);
    // The formula itself jumps where a feature crosses the radius (the count n(p) changes by
    // one), so a resampled grid cannot match it pixel for pixel there: compare on average.
    const double mean_abs = cv::norm(fast.confidence, direct.confidence, cv::NORM_L1) /
                            static_cast<double>(size.area());
    EXPECT_LT(mean_abs, bound) << "grid " << g;
    const double disagree =
        cv::countNonZero(fast.labels != direct.labels) / static_cast<double>(size.area());
    EXPECT_LT(disagree, 0.02) << "grid " << g;
  }
}

TEST(MembershipSegmenter, LabelsFollowThePlantedClassesAndThreshold) {
  const cv::Size size(150, 60);
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(size, 10, positions, memberships);
  SegmentationParams p;
  p.radius_px = 12;
  p.sigma_px = 6;
  p.threshold = 0.1;
  Segmentation out;
  MembershipSegmenter seg(p);
  seg.segment(positions, memberships, size, out);
  EXPECT_EQ(out.labels.at<std::uint8_t>(30, 20), 1);
  EXPECT_EQ(out.labels.at<std::uint8_t>(30, 75), 2);
  EXPECT_EQ(out.labels.at<std::uint8_t>(30, 130), 3);
  // A threshold above every membership leaves everything unknown.
  p.threshold = 0.99;
  seg.setParams(p);
  seg.segment(positions, memberships, size, out);
  EXPECT_EQ(cv::countNonZero(out.labels), 0);
  // No features: all unknown, confidence 0.
  p.threshold = 0.1;
  seg.setParams(p);
  seg.segment({}, cv::Mat(), size, out);
  EXPECT_EQ(cv::countNonZero(out.labels), 0);
  EXPECT_EQ(cv::countNonZero(out.confidence), 0);
}

TEST(MembershipSegmenter, RefusesBadParametersAndInput) {
  SegmentationParams p;
  p.radius_px = 0;
  EXPECT_THROW(MembershipSegmenter{p}, common::InvalidParameter);
  p = {};
  p.threshold = 1.5;
  EXPECT_THROW(MembershipSegmenter{p}, common::InvalidParameter);
  MembershipSegmenter seg;
  Segmentation out;
  // One class is no class set; two rows for one feature; memberships that are not float.
  EXPECT_THROW(seg.segment({{1, 1}}, cv::Mat::zeros(1, 1, CV_32F), {10, 10}, out),
               common::InvalidInput);
  EXPECT_THROW(seg.segment({{1, 1}}, cv::Mat::zeros(1, 17, CV_32F), {10, 10}, out),
               common::InvalidInput);
  EXPECT_THROW(seg.segment({{1, 1}}, cv::Mat::zeros(2, 3, CV_32F), {10, 10}, out),
               common::InvalidInput);
  EXPECT_THROW(seg.segment({{1, 1}}, cv::Mat::zeros(1, 3, CV_64F), {10, 10}, out),
               common::InvalidInput);
  EXPECT_THROW(seg.segment({}, cv::Mat(), {0, 10}, out), common::InvalidInput);
}

// Class sets of their own: 2 to 16 classes (memberships of one to five 4-lane vectors per cell)
// give what the formula gives, and each band its class.
TEST(MembershipSegmenter, AnyClassCountIsTheDirectFormula) {
  const cv::Size size(192, 48);
  for (const int classes : {2, 3, 4, 7, 8, 16}) {
    std::vector<cv::Point2f> positions;
    cv::Mat memberships;
    plantedFeatures(size, 6, positions, memberships, classes);
    SegmentationParams p;
    p.radius_px = 9;
    p.sigma_px = 5;
    p.threshold = 0.2;
    p.grid_factor = 1;
    Segmentation fast, direct;
    MembershipSegmenter(p).segment(positions, memberships, size, fast);
    MembershipSegmenter::segmentDirect(positions, memberships, size, p, direct);
    EXPECT_LT(cv::norm(fast.confidence, direct.confidence, cv::NORM_INF), 1e-5) << classes;
    EXPECT_LE(cv::countNonZero(fast.labels != direct.labels), 2) << classes;
    p.grid_factor = 4;
    MembershipSegmenter(p).segment(positions, memberships, size, fast);
    double max_label = 0;
    cv::minMaxLoc(fast.labels, nullptr, &max_label);
    EXPECT_EQ(max_label, classes);
    for (int c = 0; c < classes; ++c) {
      const int x = (2 * c + 1) * size.width / (2 * classes);  // the middle of band c
      EXPECT_EQ(fast.labels.at<std::uint8_t>(size.height / 2, x), c + 1)
          << classes << " classes, band " << c;
    }
  }
}

}  // namespace
}  // namespace ir_terrain::segmentation
