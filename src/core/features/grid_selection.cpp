#include "ir_terrain/features/grid_selection.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::features {

namespace {

// Strict weak order: stronger first, then top-to-bottom, left-to-right, smaller first.
bool stronger(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
  if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
  return a.size < b.size;
}

int cellIndex(float v, int cell, int count) {
  int c = static_cast<int>(std::floor(v / static_cast<float>(cell)));
  return c < 0 ? 0 : (c >= count ? count - 1 : c);
}

}  // namespace

void GridSelectionParams::validate() const {
  common::requireRange("GridSelectionParams", "cell_size_px", cell_size_px, 1, 4096);
  common::requireParameter(max_features >= 0, "GridSelectionParams", "max_features", max_features,
                           "must be >= 0 (0 = no cap)");
}

void selectStrongestPerCell(int cell_size_px, cv::Size image_size,
                            std::vector<cv::KeyPoint>& keypoints, std::vector<int>& scratch) {
  // Only the lower bound: that is what the division below needs.
  common::requireParameter(cell_size_px >= 1, "GridSelectionParams", "cell_size_px", cell_size_px,
                           "must be in [1, 4096]");
  if (keypoints.empty()) return;
  const int cols = std::max(1, (image_size.width + cell_size_px - 1) / cell_size_px);
  const int rows = std::max(1, (image_size.height + cell_size_px - 1) / cell_size_px);
  const size_t cells = static_cast<size_t>(cols) * rows;
  if (scratch.size() < cells) scratch.resize(cells);
  std::fill(scratch.begin(), scratch.begin() + cells, -1);
  const int n = static_cast<int>(keypoints.size());
  auto cellOf = [&](const cv::KeyPoint& kp) {
    return static_cast<size_t>(cellIndex(kp.pt.y, cell_size_px, rows)) * cols +
           cellIndex(kp.pt.x, cell_size_px, cols);
  };
  for (int i = 0; i < n; ++i) {
    int& best = scratch[cellOf(keypoints[i])];
    if (best < 0 || keypoints[i].response > keypoints[best].response) best = i;
  }
  int kept = 0;
  for (int i = 0; i < n; ++i) {
    if (scratch[cellOf(keypoints[i])] == i) keypoints[kept++] = keypoints[i];
  }
  keypoints.resize(kept);
}

void selectFeatures(const GridSelectionParams& params, cv::Size image_size,
                    std::vector<cv::KeyPoint>& keypoints, std::vector<int>& scratch) {
  params.validate();
  if (params.enabled) selectStrongestPerCell(params.cell_size_px, image_size, keypoints, scratch);
  if (params.max_features > 0 && keypoints.size() > static_cast<size_t>(params.max_features)) {
    std::nth_element(keypoints.begin(), keypoints.begin() + params.max_features, keypoints.end(),
                     stronger);
    keypoints.resize(params.max_features);
  }
  std::sort(keypoints.begin(), keypoints.end(), stronger);
}

}  // namespace ir_terrain::features
