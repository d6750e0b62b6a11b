#include "ir_terrain/tracking/feature_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::tracking {

void MatchingParams::validate() const {
  common::requireParameter(search_radius_px > 0 && search_radius_px <= 2000, "MatchingParams",
                           "search_radius_px", search_radius_px, "must be in (0, 2000]");
  common::requireParameter(max_descriptor_distance > 0 && max_descriptor_distance <= 2,
                           "MatchingParams", "max_descriptor_distance", max_descriptor_distance,
                           "must be in (0, 2]");
}

FeatureMatcher::FeatureMatcher(const MatchingParams& params) {
  setParams(params);
}

void FeatureMatcher::setParams(const MatchingParams& params) {
  params.validate();
  params_ = params;
}

namespace {

float squaredDistance(const float* a, const float* b, int n) {
  float sum = 0;
  for (int k = 0; k < n; ++k) {
    const float d = a[k] - b[k];
    sum += d * d;
  }
  return sum;
}

}  // namespace

void FeatureMatcher::match(const std::vector<cv::Point2f>& predicted,
                           const cv::Mat& previous_descriptors,
                           const std::vector<int>& previous_class_ids,
                           const std::vector<cv::KeyPoint>& current,
                           const cv::Mat& current_descriptors, std::vector<int>& match_of) {
  match_of.assign(current.size(), -1);
  if (predicted.empty() || current.empty()) return;
  if (previous_descriptors.rows != static_cast<int>(predicted.size()) ||
      previous_class_ids.size() != predicted.size() ||
      current_descriptors.rows != static_cast<int>(current.size()) ||
      previous_descriptors.type() != CV_32F || current_descriptors.type() != CV_32F ||
      previous_descriptors.cols != current_descriptors.cols) {
    throw common::InvalidInput(
        "FeatureMatcher: positions, descriptors and class ids disagree in size");
  }
  const float radius = static_cast<float>(params_.search_radius_px);
  const float r2 = radius * radius;
  const float max_d2 =
      static_cast<float>(params_.max_descriptor_distance * params_.max_descriptor_distance);
  const int dims = current_descriptors.cols;

  // Bucket the predicted positions; cells of the search radius, so a query visits 3 x 3 cells.
  // The grid spans the current features (inside the image) plus the radius: a prediction
  // outside it matches nothing, and a far-off one (a point projected by a bad pose, at 1e9 px)
  // must not size the grid.
  float min_x = std::numeric_limits<float>::max(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  for (const auto& k : current) {
    min_x = std::min(min_x, k.pt.x), max_x = std::max(max_x, k.pt.x);
    min_y = std::min(min_y, k.pt.y), max_y = std::max(max_y, k.pt.y);
  }
  min_x -= radius, min_y -= radius, max_x += radius, max_y += radius;
  if (!(max_x - min_x < 1e6f && max_y - min_y < 1e6f)) {
    throw common::InvalidInput(
        "FeatureMatcher: current features span more than 1e6 px (or are not finite)");
  }
  const int cols = static_cast<int>((max_x - min_x) / radius) + 1;
  const int rows = static_cast<int>((max_y - min_y) / radius) + 1;
  auto inGrid = [&](const cv::Point2f& p) {
    return p.x >= min_x && p.x <= max_x && p.y >= min_y && p.y <= max_y;  // false for NaN
  };
  auto cellOf = [&](float x, float y, int* cx, int* cy) {
    *cx = std::min(cols - 1, static_cast<int>((x - min_x) / radius));
    *cy = std::min(rows - 1, static_cast<int>((y - min_y) / radius));
  };
  cell_start_.assign(static_cast<size_t>(cols) * rows + 1, 0);
  for (const auto& p : predicted) {
    if (!inGrid(p)) continue;
    int cx, cy;
    cellOf(p.x, p.y, &cx, &cy);
    ++cell_start_[static_cast<size_t>(cy) * cols + cx + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_items_.resize(cell_start_.back());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t j = 0; j < predicted.size(); ++j) {
    if (!inGrid(predicted[j])) continue;
    int cx, cy;
    cellOf(predicted[j].x, predicted[j].y, &cx, &cy);
    cell_items_[fill[static_cast<size_t>(cy) * cols + cx]++] = static_cast<int>(j);
  }

  best_for_previous_.assign(predicted.size(), std::numeric_limits<float>::max());
  best_current_of_previous_.assign(predicted.size(), -1);
  for (size_t i = 0; i < current.size(); ++i) {
    const cv::Point2f& x = current[i].pt;
    int cx, cy;
    cellOf(x.x, x.y, &cx, &cy);
    const float* di = current_descriptors.ptr<float>(static_cast<int>(i));
    float best = max_d2;
    int best_j = -1;
    for (int gy = std::max(0, cy - 1); gy <= std::min(rows - 1, cy + 1); ++gy) {
      for (int gx = std::max(0, cx - 1); gx <= std::min(cols - 1, cx + 1); ++gx) {
        const size_t cell = static_cast<size_t>(gy) * cols + gx;
        for (int k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const int j = cell_items_[k];
          const float dx = predicted[j].x - x.x, dy = predicted[j].y - x.y;
          if (dx * dx + dy * dy >= r2 || previous_class_ids[j] != current[i].class_id) continue;
          const float d2 = squaredDistance(di, previous_descriptors.ptr<float>(j), dims);
          if (d2 < best) best = d2, best_j = j;
          if (d2 < best_for_previous_[j]) {
            best_for_previous_[j] = d2;
            best_current_of_previous_[j] = static_cast<int>(i);
          }
        }
      }
    }
    match_of[i] = best_j;
  }
  if (params_.mutual) {
    for (size_t i = 0; i < current.size(); ++i) {
      const int j = match_of[i];
      if (j >= 0 && best_current_of_previous_[j] != static_cast<int>(i)) match_of[i] = -1;
    }
  }
}

}  // namespace ir_terrain::tracking
