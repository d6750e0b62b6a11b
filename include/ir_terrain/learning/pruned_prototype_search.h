// The pruned prototype search: k-nearest-neighbour search (Euclidean) over descriptor rows, a
// brute force over contiguous float arrays pruned by lower bounds, so that most rows cost a few
// fused multiply-adds, many none, and only a handful a full distance. Exact without a row
// budget; with one (what the NN classifier uses) it answers approximately at a bounded cost.
//
// build() moves the rows into their principal axes (centred and rotated: distances do not
// change) and splits them into up to 8 cells, by the second coordinate and then the third, each
// cell sorted by the first coordinate. Every row's coordinates are kept in blocks of 8, one SIMD
// lane per row: the first `bound_dims` in one array, the rest in another. A partial squared
// distance over some of the coordinates is a lower bound of the full one; so is the squared gap
// between the query and a cell's range of second and third coordinates, plus that of the first
// coordinate to a group of 32 rows. A query visits the cells nearest first; in each it starts at
// its place in the sorted order and works outwards, nearer side first, 128 rows at a time: it
// computes the first `bound_dims` coordinates' bound of those rows, continues it 8 coordinates
// at a time for the groups of 32 where some row is still not farther than the k-th best distance
// found so far (stopping when none is), measures in full only the rows that pass all the
// coordinates, and leaves a cell's side, or the cell, once the gaps alone are farther. (With a
// row budget it stops after that many rows: then the answer is approximate.) On the
// default drive's 6,953 condensed U-SURF-36 prototypes a query computes the first bound for
// 45-49 % of the rows (57-60 % in the first coordinate's order alone), continues it for about
// 28 groups and measures about 9.5 rows in full, 8 of them first guesses (the first bound alone
// passed about 125). Without a row budget the answer is the brute force's, up to float rounding
// (the bounds allow for theirs). The kernels are vector code at the SIMD level in use when build()
// runs (ir_terrain/common/simd_level.h: 128-bit at the baseline, 256-bit with AVX2 and FMA), or
// plain C++ (use_simd = false). The cells are built at load time (about 25 ms for those
// prototypes).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::learning {

struct PrunedSearchKernels;

struct PrunedSearchParams {
  int bound_dims = 10;  ///< coordinates of the first lower bound, in [1, 16] (capped at columns)
  /// 0: exact. Otherwise a query stops once the first bound was computed for this many rows
  /// (whole steps of 32-128 rows, so a few more) and returns the nearest rows found so far:
  /// approximate, at a bounded cost per query. The cells' sides are then visited smallest gap
  /// first over all the cells (not cell by cell), so that the rows looked at are the likeliest.
  /// On the default drive's 6,953 prototypes a budget of 1,500 rows gives 96.81 % held-out
  /// accuracy against the exact search's 96.92 %, in about 0.7 of its time (doc/benchmarks.md).
  int row_budget = 0;
  /// Vector code at the SIMD level in use (simd_level.h); false: plain C++, one row at a time
  /// (same answers up to float rounding).
  bool use_simd = true;
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class PrunedPrototypeSearch {
 public:
  explicit PrunedPrototypeSearch(const PrunedSearchParams& params = {});

  /// Indexes the rows of `descriptors` (CV_32F, non-empty; copied, rotated).
  void build(const cv::Mat& descriptors);
  bool empty() const { return size_ == 0; }
  int size() const { return size_; }

  /// The k nearest rows of every query row: indices (CV_32S) and Euclidean distances (CV_32F),
  /// both queries.rows x k, nearest first. k is capped at size().
  void knn(const cv::Mat& queries, int k, cv::Mat& indices, cv::Mat& distances) const;

  const PrunedSearchParams& params() const { return params_; }

 private:
  /// A cell: groups [first_group, end_group) and the range of its rows' second and third
  /// coordinates (zero when there are fewer columns).
  struct Cell {
    int first_group = 0, end_group = 0;
    float lo[2] = {0, 0}, hi[2] = {0, 0};
  };

  /// One query, already centred and rotated (padded_dims_ values): the k nearest rows.
  void searchOne(const float* query, int k, float* partial, float* group_min, int* indices,
                 float* squared) const;

  PrunedSearchParams params_;
  int size_ = 0;
  int dims_ = 0;         ///< descriptor columns
  int padded_dims_ = 0;  ///< dims_ rounded up to a multiple of 8 (zeros after dims_)
  int bound_dims_ = 0;   ///< min(params_.bound_dims, dims_)
  int stages_ = 0;       ///< of 8 coordinates after the first bound_dims_ (zeros after dims_)
  int blocks_ = 0;       ///< of 8 row slots, whole groups of 4 blocks; each cell is padded
  /// dims_ x dims_: [d * dims_ + r] = coordinate d of the r-th principal axis.
  std::vector<float> axes_by_column_;
  std::vector<float> mean_in_axes_;  ///< the rows' mean in those axes
  /// blocks_ * 8 slots x padded_dims_: the rows in the principal axes, cell by cell, each cell
  /// sorted by the first coordinate (zeros in padding slots).
  std::vector<float> rotated_;
  std::vector<int> row_of_;  ///< row of descriptors for each slot (-1: padding)
  std::vector<Cell> cells_;
  /// First coordinate of the first and of the last row of each group of 32 slots.
  std::vector<float> group_first_, group_last_;
  /// blocks_ x bound_dims_ x 8: coordinate d of slots 8b..8b+7 at [(b * bound_dims_ + d) * 8].
  std::vector<float> lanes_;
  std::vector<float> lane_norms_;  ///< blocks_ x 8: their squared norms (NaN: padding)
  /// blocks_ x (8 stages_) x 8: the other coordinates, [(b * 8 stages_ + e) * 8 + lane] for
  /// coordinate bound_dims_ + e; rest_norms_: blocks_ x stages_ x 8, squared norm per stage.
  std::vector<float> rest_, rest_norms_;
  float max_norm_ = 0;  ///< largest squared norm of a row: scales the rounding slack
  const PrunedSearchKernels* kernels_ = nullptr;  ///< chosen at build()
};

}  // namespace ir_terrain::learning
