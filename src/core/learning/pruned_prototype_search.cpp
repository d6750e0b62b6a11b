#include "ir_terrain/learning/pruned_prototype_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "pruned_prototype_search_kernels.h"

namespace ir_terrain::learning {

namespace {

constexpr int kMaxBoundDims = 16;
// Cells: up to 4 by the second coordinate and 2 by the third, each at least this many rows (a
// cell's search has a fixed cost; on the default drive's prototypes 8 cells of ~870 rows were
// fastest of the splits tried).
constexpr int kCellsBySecond = 4;
constexpr int kCellsByThird = 2;
constexpr int kMinCellRows = 512;
// Marks a row that needs no measuring: padding lanes, and rows already measured. Every ordered
// comparison with NaN is false, so such a row is never the lane minimum nor a candidate.
const float kSkip = std::numeric_limits<float>::quiet_NaN();

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The plain C++ kernels (pruned_prototype_search_kernels.h says what each does).
void boundGroupsPlain(const float* lanes, const float* lane_norms, int groups, int m,
                      const float* minus_2q, float q_norm, float* partial, float* group_min,
                      int* best) {
  const float inf = std::numeric_limits<float>::infinity();
  float best_value[kLanes];
  std::fill(best_value, best_value + kLanes, inf);
  if (best) std::fill(best, best + kLanes, -1);
  for (int b = 0; b < groups * kGroupBlocks; ++b) {
    const float* block = lanes + static_cast<size_t>(b) * m * kLanes;
    float acc[kLanes];
    for (int l = 0; l < kLanes; ++l) acc[l] = lane_norms[b * kLanes + l] + q_norm;
    for (int d = 0; d < m; ++d) {
      for (int l = 0; l < kLanes; ++l) acc[l] += minus_2q[d * kLanes] * block[d * kLanes + l];
    }
    float* g = group_min + b / kGroupBlocks * kLanes;
    for (int l = 0; l < kLanes; ++l) {
      partial[b * kLanes + l] = acc[l];
      if (b % kGroupBlocks == 0) g[l] = inf;
      if (acc[l] < g[l]) g[l] = acc[l];
      if (best && acc[l] < best_value[l]) {
        best_value[l] = acc[l];
        best[l] = b * kLanes + l;
      }
    }
  }
}

// Bit l set when values[l] <= limit (never for NaN).
unsigned laneMaskPlain(const float* values, float limit) {
  unsigned mask = 0;
  for (int l = 0; l < kLanes; ++l) mask |= static_cast<unsigned>(values[l] <= limit) << l;
  return mask;
}

// The first group from `group` on with a lane minimum <= limit; `groups` if there is none.
int nextGroupPlain(const float* group_min, int group, int groups, float limit) {
  for (; group < groups; ++group) {
    if (laneMaskPlain(group_min + group * kLanes, limit)) return group;
  }
  return groups;
}

float squaredDistancePlain(const float* a, const float* b, int n) {
  float sum = 0;
  for (int i = 0; i < n; ++i) {
    const float t = a[i] - b[i];
    sum += t * t;
  }
  return sum;
}

unsigned extendGroupPlain(const float* rest, const float* rest_norms, int stages,
                          const StageTerms& q, const float* start, float limit) {
  float acc[kGroupRows];
  std::copy(start, start + kGroupRows, acc);
  unsigned mask = 0;
  for (int r = 0; r < kGroupRows; ++r) mask |= static_cast<unsigned>(acc[r] <= limit) << r;
  for (int s = 0; s < stages && mask; ++s) {
    mask = 0;
    for (int r = 0; r < kGroupRows; ++r) {
      const int block = r / kLanes, lane = r % kLanes;
      const float* p = rest + (static_cast<size_t>(block) * stages + s) * kStageDims * kLanes;
      float a = acc[r] + rest_norms[(block * stages + s) * kLanes + lane] + q.norm[s];
      for (int e = 0; e < kStageDims; ++e) {
        a += q.minus_2q[s * kStageDims + e] * p[e * kLanes + lane];
      }
      acc[r] = a;
      mask |= static_cast<unsigned>(a <= limit) << r;
    }
  }
  return mask;
}

// Groups whose bounds a search computes first, around the query, and then per step outwards.
constexpr int kStartGroups = 4;
constexpr int kStepGroups = 4;

}  // namespace

const PrunedSearchKernels& prunedSearchKernels(common::SimdLevel level) {
#ifdef IR_TERRAIN_AVX2_KERNELS
  if (level == common::SimdLevel::kAvx2) return kernels_avx2::kPrunedSearchKernels;
#endif
  (void)level;
  return kernels_baseline::kPrunedSearchKernels;
}

const PrunedSearchKernels& plainPrunedSearchKernels() {
  // The rotation is plain loops at every level: the baseline's.
  static const PrunedSearchKernels plain = {boundGroupsPlain, extendGroupPlain, nextGroupPlain,
                                            squaredDistancePlain,
                                            kernels_baseline::kPrunedSearchKernels.to_axes};
  return plain;
}

void PrunedSearchParams::validate() const {
  common::requireParameter(bound_dims >= 1 && bound_dims <= kMaxBoundDims, "PrunedSearchParams",
                           "bound_dims", bound_dims, "must be in [1, 16]");
  common::requireParameter(row_budget >= 0, "PrunedSearchParams", "row_budget", row_budget,
                           "must be 0 (exact) or positive");
}

PrunedPrototypeSearch::PrunedPrototypeSearch(const PrunedSearchParams& params) : params_(params) {
  params_.validate();
}

void PrunedPrototypeSearch::build(const cv::Mat& descriptors) {
  if (descriptors.type() != CV_32F || descriptors.rows == 0) {
    throw common::InvalidInput(
        "PrunedPrototypeSearch: descriptors must be a non-empty CV_32F matrix");
  }
  if (descriptors.cols > kMaxStages * kStageDims) {
    throw common::InvalidInput("PrunedPrototypeSearch: at most " +
                               std::to_string(kMaxStages * kStageDims) + " columns");
  }
  size_ = descriptors.rows;
  dims_ = descriptors.cols;
  padded_dims_ = (dims_ + kLanes - 1) / kLanes * kLanes;
  bound_dims_ = std::min(params_.bound_dims, dims_);
  stages_ = (dims_ - bound_dims_ + kStageDims - 1) / kStageDims;
  // Chosen once: rows and queries go through the same rotation, so that a row's distance to its
  // own copy is exactly 0.
  kernels_ =
      params_.use_simd ? &prunedSearchKernels(common::simdLevel()) : &plainPrunedSearchKernels();

  // Principal axes by decreasing variance: the bound's few coordinates then carry most of every
  // distance. Any orthonormal axes keep the bound valid; these make it tight.
  const cv::Mat rows = descriptors.isContinuous() ? descriptors : descriptors.clone();
  const Eigen::MatrixXd x =
      Eigen::Map<const RowMatrixF>(rows.ptr<float>(), size_, dims_).cast<double>();
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(centred.transpose() * centred /
                                                              size_);
  // axes_by_column_[d * dims + r] = coordinate d of axis r; eigenvalues come in increasing order.
  axes_by_column_.resize(static_cast<size_t>(dims_) * dims_);
  for (int d = 0; d < dims_; ++d) {
    for (int r = 0; r < dims_; ++r) {
      axes_by_column_[static_cast<size_t>(d) * dims_ + r] =
          static_cast<float>(solver.eigenvectors()(d, dims_ - 1 - r));
    }
  }
  mean_in_axes_.assign(dims_, 0.0f);
  for (int r = 0; r < dims_; ++r) {
    double sum = 0;
    for (int d = 0; d < dims_; ++d) {
      sum += axes_by_column_[static_cast<size_t>(d) * dims_ + r] * mean[d];
    }
    mean_in_axes_[r] = static_cast<float>(sum);
  }
  std::vector<float> rotated(static_cast<size_t>(size_) * padded_dims_, 0.0f);
  for (int j = 0; j < size_; ++j) {
    kernels_->to_axes(rows.ptr<float>(j), axes_by_column_.data(), mean_in_axes_.data(), dims_,
                      rotated.data() + static_cast<size_t>(j) * padded_dims_);
  }
  auto coordinate = [&](int row, int d) {
    return d < dims_ ? rotated[static_cast<size_t>(row) * padded_dims_ + d] : 0.0f;
  };
  auto sortBy = [&](std::vector<int>::iterator first, std::vector<int>::iterator last, int d) {
    std::stable_sort(first, last,
                     [&](int a, int b) { return coordinate(a, d) < coordinate(b, d); });
  };

  // Cells of equal counts by the second coordinate, then by the third; each sorted by the first,
  // so that a search can leave a cell's side where that coordinate alone is too far, and padded
  // to whole groups.
  std::vector<int> order(size_);
  for (int j = 0; j < size_; ++j) order[j] = j;
  const int by_second = dims_ > 1 ? std::clamp(size_ / (2 * kMinCellRows), 1, kCellsBySecond) : 1;
  sortBy(order.begin(), order.end(), 1);
  row_of_.clear();
  cells_.clear();
  for (int i = 0; i < by_second; ++i) {
    const auto strip = order.begin() + static_cast<long>(size_) * i / by_second;
    const auto strip_end = order.begin() + static_cast<long>(size_) * (i + 1) / by_second;
    const int strip_rows = static_cast<int>(strip_end - strip);
    const int by_third = dims_ > 2 ? std::clamp(strip_rows / kMinCellRows, 1, kCellsByThird) : 1;
    const float second_lo = coordinate(*strip, 1), second_hi = coordinate(*(strip_end - 1), 1);
    sortBy(strip, strip_end, 2);
    for (int c = 0; c < by_third; ++c) {
      const auto first = strip + static_cast<long>(strip_rows) * c / by_third;
      const auto last = strip + static_cast<long>(strip_rows) * (c + 1) / by_third;
      Cell cell;
      cell.lo[0] = second_lo;
      cell.hi[0] = second_hi;
      cell.lo[1] = coordinate(*first, 2);
      cell.hi[1] = coordinate(*(last - 1), 2);
      sortBy(first, last, 0);
      cell.first_group = static_cast<int>(row_of_.size()) / kGroupRows;
      row_of_.insert(row_of_.end(), first, last);
      row_of_.resize((row_of_.size() + kGroupRows - 1) / kGroupRows * kGroupRows, -1);
      cell.end_group = static_cast<int>(row_of_.size()) / kGroupRows;
      cells_.push_back(cell);
    }
  }

  const int slots = static_cast<int>(row_of_.size());
  const int groups = slots / kGroupRows;
  blocks_ = groups * kGroupBlocks;
  const int rest_dims = stages_ * kStageDims;
  rotated_.assign(static_cast<size_t>(slots) * padded_dims_, 0.0f);
  lanes_.assign(static_cast<size_t>(blocks_) * bound_dims_ * kLanes, 0.0f);
  lane_norms_.assign(static_cast<size_t>(blocks_) * kLanes, kSkip);
  rest_.assign(static_cast<size_t>(blocks_) * rest_dims * kLanes, 0.0f);
  rest_norms_.assign(static_cast<size_t>(blocks_) * stages_ * kLanes, 0.0f);
  group_first_.assign(groups, 0.0f);
  group_last_.assign(groups, 0.0f);
  max_norm_ = 0;
  for (int j = 0; j < slots; ++j) {
    if (row_of_[j] < 0) continue;  // padding comes last in its group
    float* dst = rotated_.data() + static_cast<size_t>(j) * padded_dims_;
    const float* src = rotated.data() + static_cast<size_t>(row_of_[j]) * padded_dims_;
    std::copy(src, src + padded_dims_, dst);
    const size_t block = j / kLanes;
    const int lane = j % kLanes;
    float norm = 0;
    for (int d = 0; d < bound_dims_; ++d) {
      lanes_[(block * bound_dims_ + d) * kLanes + lane] = dst[d];
      norm += dst[d] * dst[d];
    }
    lane_norms_[j] = norm;
    for (int e = 0; e < rest_dims && bound_dims_ + e < dims_; ++e) {
      const float v = dst[bound_dims_ + e];
      rest_[(block * rest_dims + e) * kLanes + lane] = v;
      rest_norms_[(block * stages_ + e / kStageDims) * kLanes + lane] += v * v;
      norm += v * v;
    }
    max_norm_ = std::max(max_norm_, norm);
    if (j % kGroupRows == 0) group_first_[j / kGroupRows] = dst[0];
    group_last_[j / kGroupRows] = dst[0];
  }
}

void PrunedPrototypeSearch::searchOne(const float* query, int k, float* partial, float* group_min,
                                      int* indices, float* squared) const {
  float q_norm = 0;
  for (int d = 0; d < bound_dims_; ++d) q_norm += query[d] * query[d];
  float minus_2q[kMaxBoundDims * kLanes];
  for (int d = 0; d < bound_dims_; ++d) std::fill_n(minus_2q + d * kLanes, kLanes, -2 * query[d]);
  StageTerms rest_terms;
  float full_norm = q_norm;
  for (int s = 0; s < stages_; ++s) {
    rest_terms.norm[s] = 0;
    for (int e = s * kStageDims; e < (s + 1) * kStageDims; ++e) {
      const int d = bound_dims_ + e;
      const float v = d < dims_ ? query[d] : 0.0f;
      rest_terms.minus_2q[e] = -2 * v;
      rest_terms.norm[s] += v * v;
    }
    full_norm += rest_terms.norm[s];
  }
  // Bounds of the groups [first, last), and the lane minima of their rows if lane_best is set.
  int bounded = 0;  ///< rows whose first bound was computed, against a row budget
  auto bound = [&](int first, int last, int* lane_best) {
    bounded += (last - first) * kGroupRows;
    const int block = first * kGroupBlocks;
    kernels_->bound_groups(lanes_.data() + static_cast<size_t>(block) * bound_dims_ * kLanes,
                           lane_norms_.data() + block * kLanes, last - first, bound_dims_, minus_2q,
                           q_norm, partial + block * kLanes, group_min + first * kLanes, lane_best);
    if (!lane_best) return;
    for (int l = 0; l < kLanes; ++l) {
      if (lane_best[l] >= 0) lane_best[l] += block * kLanes;
    }
  };

  int count = 0;
  auto measure = [&](int row) {
    const float d = kernels_->squared_distance(
        query, rotated_.data() + static_cast<size_t>(row) * padded_dims_, padded_dims_);
    partial[row] = kSkip;
    if (count == k && !(d < squared[k - 1])) return;
    int pos = count < k ? count++ : k - 1;
    for (; pos > 0 && squared[pos - 1] > d; --pos) {
      squared[pos] = squared[pos - 1];
      indices[pos] = indices[pos - 1];
    }
    squared[pos] = d;
    indices[pos] = row;
  };
  // The bounds are computed as |q|^2 + |p|^2 - 2 q.p in floats: allow for their rounding, so
  // that a row is never skipped on a bound that exceeds its true distance only by rounding.
  const float slack = 1e-5f * (full_norm + max_norm_);
  const float inf = std::numeric_limits<float>::infinity();
  auto limit = [&] { return count == k ? squared[k - 1] + slack : inf; };
  float current = limit();
  // Measures the rows of groups [first, last) whose bound over all the coordinates does not
  // exceed the limit. A measured row's partial is kSkip, so it is never measured again.
  auto scan = [&](int first, int last) {
    for (int group = first; group < last; ++group) {
      group = kernels_->next_group(group_min, group, last, current);
      if (group >= last) break;
      const int block = group * kGroupBlocks;
      for (unsigned mask = kernels_->extend_group(
               rest_.data() + static_cast<size_t>(block) * stages_ * kStageDims * kLanes,
               rest_norms_.data() + static_cast<size_t>(block) * stages_ * kLanes, stages_,
               rest_terms, partial + block * kLanes, current);
           mask; mask &= mask - 1) {
        measure(block * kLanes + __builtin_ctz(mask));
        current = limit();
      }
    }
  };

  // The cells nearest first (squared gap in the second and third coordinates).
  const int cells = static_cast<int>(cells_.size());
  int order[kCellsBySecond * kCellsByThird];
  float cell_gap[kCellsBySecond * kCellsByThird];
  for (int c = 0; c < cells; ++c) {
    cell_gap[c] = 0;
    for (int a = 0; a < 2 && a + 1 < dims_; ++a) {
      const float v = query[a + 1];
      const float gap = std::max({0.0f, cells_[c].lo[a] - v, v - cells_[c].hi[a]});
      cell_gap[c] += gap * gap;
    }
    int i = c;
    for (; i > 0 && cell_gap[order[i - 1]] > cell_gap[c]; --i) order[i] = order[i - 1];
    order[i] = c;
  }
  // Row numbers of descriptors, and no neighbour (-1) where fewer than k rows were found.
  auto finish = [&] {
    for (int j = 0; j < count; ++j) indices[j] = row_of_[indices[j]];
    for (; count < k; ++count) {  // only for a query holding NaN: nothing compares
      indices[count] = -1;
      squared[count] = inf;
    }
  };
  // [left, right): `width` groups of a cell around the query's place in its sorted order (fewer
  // at the cell's ends; none for width 0).
  auto around = [&](const Cell& cell, int width, int& left, int& right) {
    const int begin = cell.first_group, end = cell.end_group;
    const int centre = static_cast<int>(
        std::upper_bound(group_first_.begin() + begin, group_first_.begin() + end, query[0]) -
        group_first_.begin() - 1);
    left = std::clamp(centre - width / 2, begin, std::max(begin, end - width));
    right = std::min(end, left + width);
  };
  // The first groups of the nearest cell: each lane's best bound there is measured first, a good
  // first guess that makes the limit tight from the start.
  auto startNearest = [&](int left, int right) {
    int lane_best[kLanes];
    bound(left, right, lane_best);
    for (int row : lane_best) {
      if (row >= 0) measure(row);
    }
    current = limit();
    scan(left, right);
  };
  // The first coordinate's gap to the next group below `left` / above `right` (inf at the cell's
  // ends), and the growth of [left, right) by kStepGroups on that side.
  auto gapBelow = [&](const Cell& cell, int left) {
    return left > cell.first_group ? std::max(0.0f, query[0] - group_last_[left - 1]) : inf;
  };
  auto gapAbove = [&](const Cell& cell, int right) {
    return right < cell.end_group ? std::max(0.0f, group_first_[right] - query[0]) : inf;
  };
  auto growBelow = [&](const Cell& cell, int& left) {
    const int first = std::max(cell.first_group, left - kStepGroups);
    bound(first, left, nullptr);
    scan(first, left);
    left = first;
  };
  auto growAbove = [&](const Cell& cell, int& right) {
    const int last = std::min(cell.end_group, right + kStepGroups);
    bound(right, last, nullptr);
    scan(right, last);
    right = last;
  };
  if (params_.row_budget > 0) {
    // With a row budget: every cell's visited range [left, right) grows a side at a time, the side
    // with the smallest gap (the first coordinate's, squared, plus the cell's) over all the cells,
    // so that the rows the budget pays for are the likeliest (on the default drive, 1,500 rows of
    // margin 0.1's prototypes: 96.81 % held-out accuracy, against 96.20 % cell by cell). Exact,
    // this order is slower than cell by cell (6.3 against 5.2 ms for 1,500 queries): the limit
    // is tight later.
    int left[kCellsBySecond * kCellsByThird], right[kCellsBySecond * kCellsByThird];
    for (int c = 0; c < cells; ++c) around(cells_[c], 0, left[c], right[c]);
    around(cells_[order[0]], kStartGroups, left[order[0]], right[order[0]]);
    startNearest(left[order[0]], right[order[0]]);
    while (bounded < params_.row_budget) {
      float best_gap = inf;
      int best_cell = -1;
      bool best_below = false;
      for (int i = 0; i < cells; ++i) {
        const int c = order[i];
        const float below = gapBelow(cells_[c], left[c]), above = gapAbove(cells_[c], right[c]);
        const float gap = std::min(below, above);
        if (gap * gap + cell_gap[c] < best_gap) {
          best_gap = gap * gap + cell_gap[c];
          best_cell = c;
          best_below = below <= above;
        }
      }
      if (best_cell < 0 || best_gap > current) break;
      if (best_below) {
        growBelow(cells_[best_cell], left[best_cell]);
      } else {
        growAbove(cells_[best_cell], right[best_cell]);
      }
    }
    finish();
    return;
  }
  // Exact: the cells nearest first, one by one; the nearest soon makes the limit tight, so that
  // few rows of the others pass their bounds.
  for (int i = 0; i < cells && !(cell_gap[order[i]] > current); ++i) {
    const Cell& cell = cells_[order[i]];
    const float outside = cell_gap[order[i]];
    int left = 0, right = 0;
    if (i == 0) {
      around(cell, kStartGroups, left, right);
      startNearest(left, right);
    } else {
      around(cell, 1, left, right);
      bound(left, right, nullptr);
      scan(left, right);
    }
    // Then outwards, nearer side first, until the gaps alone exceed the limit.
    while (left > cell.first_group || right < cell.end_group) {
      const float below = gapBelow(cell, left), above = gapAbove(cell, right);
      const float gap = std::min(below, above);
      if (gap * gap + outside > current) break;
      if (below <= above) {
        growBelow(cell, left);
      } else {
        growAbove(cell, right);
      }
    }
  }
  finish();
}

void PrunedPrototypeSearch::knn(const cv::Mat& queries, int k, cv::Mat& indices,
                                cv::Mat& distances) const {
  if (empty()) throw common::InvalidInput("PrunedPrototypeSearch: knn() before build()");
  if (queries.type() != CV_32F || queries.cols != dims_) {
    throw common::InvalidInput("PrunedPrototypeSearch: queries must be CV_32F with " +
                               std::to_string(dims_) + " columns, got " +
                               std::to_string(queries.cols));
  }
  k = std::max(1, std::min(k, size_));
  indices.create(queries.rows, k, CV_32S);
  distances.create(queries.rows, k, CV_32F);
  if (queries.rows == 0) return;
  std::vector<float> rotated(static_cast<size_t>(queries.rows) * padded_dims_, 0.0f);
  std::vector<int> order(queries.rows);
  for (int i = 0; i < queries.rows; ++i) {
    kernels_->to_axes(queries.ptr<float>(i), axes_by_column_.data(), mean_in_axes_.data(), dims_,
                      rotated.data() + static_cast<size_t>(i) * padded_dims_);
    order[i] = i;
  }
  // Queries in the order of their first coordinate (NaN last): consecutive ones then visit
  // mostly the same groups, which are still in the cache (12 % faster on the default drive's
  // 1,500).
  auto first = [&](int i) {
    const float v = rotated[static_cast<size_t>(i) * padded_dims_];
    return std::isnan(v) ? std::numeric_limits<float>::infinity() : v;
  };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return first(a) < first(b); });
  std::vector<float> partial(static_cast<size_t>(blocks_) * kLanes);
  std::vector<float> group_min(static_cast<size_t>(blocks_ / kGroupBlocks) * kLanes);
  std::vector<float> squared(k);
  for (const int i : order) {
    searchOne(rotated.data() + static_cast<size_t>(i) * padded_dims_, k, partial.data(),
              group_min.data(), indices.ptr<int>(i), squared.data());
    float* out = distances.ptr<float>(i);
    for (int j = 0; j < k; ++j) out[j] = std::sqrt(squared[j]);
  }
}

}  // namespace ir_terrain::learning
