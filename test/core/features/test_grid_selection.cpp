#include <gtest/gtest.h>

#include <map>

#include <opencv2/core.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/grid_selection.h"

namespace ir_terrain::features {
namespace {

std::vector<cv::KeyPoint> randomKeypoints(int n, cv::Size size, int seed) {
  cv::RNG rng(seed);
  std::vector<cv::KeyPoint> kps;
  for (int i = 0; i < n; ++i)
    kps.emplace_back(rng.uniform(0.f, float(size.width)), rng.uniform(0.f, float(size.height)),
                     12.f, -1.f, rng.uniform(0.f, 1.f));
  return kps;
}

TEST(GridSelection, KeepsStrongestPointOfEachCell) {
  const cv::Size size(100, 70);
  const auto input = randomKeypoints(500, size, 3);
  std::map<int, float> best;
  for (const auto& kp : input) {
    const int cell = int(kp.pt.y / 16) * 100 + int(kp.pt.x / 16);
    best[cell] = std::max(best[cell], kp.response);
  }
  auto kps = input;
  std::vector<int> scratch;
  GridSelectionParams p;
  p.cell_size_px = 16;
  selectFeatures(p, size, kps, scratch);
  EXPECT_EQ(kps.size(), best.size());
  std::map<int, int> count;
  for (const auto& kp : kps) {
    const int cell = int(kp.pt.y / 16) * 100 + int(kp.pt.x / 16);
    EXPECT_EQ(++count[cell], 1) << "two points in cell " << cell;
    EXPECT_EQ(kp.response, best[cell]);
  }
  for (size_t i = 1; i < kps.size(); ++i) EXPECT_GE(kps[i - 1].response, kps[i].response);
}

TEST(GridSelection, PlainModeAndCap) {
  const cv::Size size(100, 70);
  auto kps = randomKeypoints(300, size, 5);
  std::vector<int> scratch;
  GridSelectionParams p;
  p.enabled = false;
  selectFeatures(p, size, kps, scratch);
  EXPECT_EQ(kps.size(), 300u);
  auto sorted = kps;
  p.max_features = 50;
  selectFeatures(p, size, kps, scratch);
  ASSERT_EQ(kps.size(), 50u);
  for (size_t i = 0; i < 50; ++i) EXPECT_EQ(kps[i].response, sorted[i].response);
  p.enabled = true;
  p.max_features = 5;
  auto grid = randomKeypoints(300, size, 6);
  selectFeatures(p, size, grid, scratch);
  EXPECT_EQ(grid.size(), 5u);
}

TEST(GridSelection, EmptyInputAndOutsidePoints) {
  std::vector<cv::KeyPoint> kps;
  std::vector<int> scratch;
  GridSelectionParams p;
  selectFeatures(p, {10, 10}, kps, scratch);
  EXPECT_TRUE(kps.empty());
  kps.emplace_back(-3.f, 50.f, 9.f, -1.f, 1.f);
  selectFeatures(p, {10, 10}, kps, scratch);
  EXPECT_EQ(kps.size(), 1u);
}

TEST(GridSelection, InvalidParameters) {
  GridSelectionParams p;
  p.cell_size_px = 0;
  EXPECT_THROW(p.validate(), common::InvalidParameter);
  p = GridSelectionParams();
  p.max_features = -1;
  try {
    p.validate();
    FAIL();
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("GridSelectionParams.max_features = -1"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace ir_terrain::features
