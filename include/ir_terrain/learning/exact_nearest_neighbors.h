// Exact k-nearest-neighbour search (Euclidean) over descriptor rows: a brute force over one
// contiguous float matrix, pruned by two lower bounds so that most rows cost a few fused
// multiply-adds, many none, and only a few dozen a full distance.
//
// build() moves the rows into their principal axes (centred and rotated: distances do not
// change), sorts them by their first coordinate, and keeps the first `bound_dims` coordinates
// of every row in blocks of 8, one SIMD lane per row. The squared distance over those
// coordinates is a lower bound of the full squared distance, and the first coordinate's alone
// a weaker one. A query starts at its place in the sorted order, with the rows around it, and
// works outwards, nearer side first, 128 rows at a time: it computes their bounds, measures in
// all dimensions the rows whose bound does not exceed the k-th best distance found so far, and
// stops on a side once the first coordinate alone is farther than that. On the default drive's
// condensed U-SURF-36 prototypes a query computes the bounds of about 40 % of the rows and
// measures about 25 in full. The answer is the brute force's, up to float rounding (the bounds
// allow for theirs). AVX2 and FMA are used when the CPU has them (checked at run time), plain
// C++ otherwise.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::learning {

struct ExactSearchParams {
  int bound_dims = 10;  ///< coordinates of the lower bound, in [1, 16] (capped at the columns)
  /// AVX2 and FMA when the CPU has them; false forces the plain C++ code (same answers).
  bool use_simd = true;
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class ExactNearestNeighbors {
 public:
  explicit ExactNearestNeighbors(const ExactSearchParams& params = {});

  /// Indexes the rows of `descriptors` (CV_32F, non-empty; copied, rotated).
  void build(const cv::Mat& descriptors);
  bool empty() const { return size_ == 0; }
  int size() const { return size_; }

  /// The k nearest rows of every query row: indices (CV_32S) and Euclidean distances (CV_32F),
  /// both queries.rows x k, nearest first. k is capped at size().
  void knn(const cv::Mat& queries, int k, cv::Mat& indices, cv::Mat& distances) const;

  const ExactSearchParams& params() const { return params_; }

 private:
  /// One query, already centred and rotated (padded_dims_ values): the k nearest rows.
  void searchOne(const float* query, int k, float* partial, float* group_min, int* indices,
                 float* squared) const;

  ExactSearchParams params_;
  int size_ = 0;
  int dims_ = 0;         ///< descriptor columns
  int padded_dims_ = 0;  ///< dims_ rounded up to a multiple of 8 (zeros after dims_)
  int bound_dims_ = 0;   ///< min(params_.bound_dims, dims_)
  int blocks_ = 0;       ///< ceil(size_ / 8), rounded up to whole groups of 4 blocks
  /// dims_ x dims_: [d * dims_ + r] = coordinate d of the r-th principal axis.
  std::vector<float> axes_by_column_;
  std::vector<float> mean_in_axes_;  ///< the rows' mean in those axes
  /// size_ x padded_dims_: the rows in the principal axes, sorted by their first coordinate.
  std::vector<float> rotated_;
  std::vector<int> row_of_;  ///< row of descriptors for each row of rotated_
  /// First coordinate of the first and of the last row of each group of 32 rows.
  std::vector<float> group_first_, group_last_;
  /// blocks_ x bound_dims_ x 8: coordinate d of rows 8b..8b+7 at [(b * bound_dims_ + d) * 8].
  std::vector<float> lanes_;
  std::vector<float> lane_norms_;  ///< blocks_ x 8: squared norm of the bound's coordinates
  float max_lane_norm_ = 0;        ///< scales the rounding slack of the bound
  bool simd_ = false;              ///< AVX2 and FMA in use
};

}  // namespace ir_terrain::learning
