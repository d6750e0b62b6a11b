// The pruned k-NN search's kernels (pruned_prototype_search.h), one table per SIMD level
// (simd_level.h): compiled from pruned_prototype_search_kernels.impl.h by
// pruned_prototype_search_kernels_baseline.cpp and, on x86-64,
// pruned_prototype_search_kernels_avx2.cpp; and a plain C++ table (PrunedSearchParams::use_simd =
// false, the tests' reference). Answers agree up to float rounding.
#pragma once

#include "ir_terrain/common/simd_level.h"

namespace ir_terrain::learning {

constexpr int kLanes = 8;        ///< rows per block: the layout's, whatever the vector width
constexpr int kGroupBlocks = 4;  ///< blocks per group: the scan for candidates skips whole groups
constexpr int kGroupRows = kLanes * kGroupBlocks;
constexpr int kStageDims = 8;  ///< coordinates added to the bound per stage after the first
constexpr int kMaxStages = 32;

/// What a query adds to the bound per stage: -2 q_d for its 8 coordinates and their squared norm.
struct StageTerms {
  float minus_2q[kMaxStages * kStageDims];
  float norm[kMaxStages];
};

struct PrunedSearchKernels {
  /// partial[j] = |q|^2 + |p_j|^2 - 2 q.p_j over the first m coordinates, for every row j of the
  /// `groups` groups of blocks (block b: coordinate d of its 8 rows at lanes[(b m + d) 8]);
  /// group_min[8 g + l] = the smallest partial of lane l over the blocks of group g (+inf if
  /// they are all NaN); best[l] (if not null) = the first row of lane l with the smallest partial
  /// (-1 if none). minus_2q holds -2 q_d eight times for each d.
  void (*bound_groups)(const float* lanes, const float* lane_norms, int groups, int m,
                       const float* minus_2q, float q_norm, float* partial, float* group_min,
                       int* best);
  /// Continues the bounds of the 32 rows of one group, `start` (over the first coordinates), by
  /// the stages of `rest` (the group's part of the rest of the coordinates) while some row is
  /// still <= limit. Returns the rows <= limit after the last stage (bit 8 block + lane), 0 once
  /// none is.
  unsigned (*extend_group)(const float* rest, const float* rest_norms, int stages,
                           const StageTerms& q, const float* start, float limit);
  /// The first group from `group` on with a lane minimum <= limit; `groups` if there is none.
  int (*next_group)(const float* group_min, int group, int groups, float limit);
  /// Squared Euclidean distance; n is a multiple of 8.
  float (*squared_distance)(const float* a, const float* b, int n);
  /// out = x A^T - mu A^T (axes_by_column = A^T, dims x dims; mean_in_axes = mu A^T), in one
  /// fixed order of operations, so that equal rows give bit-identical results.
  void (*to_axes)(const float* x, const float* axes_by_column, const float* mean_in_axes, int dims,
                  float* out);
};

namespace kernels_baseline {
extern const PrunedSearchKernels kPrunedSearchKernels;
}
namespace kernels_avx2 {
extern const PrunedSearchKernels kPrunedSearchKernels;
}

/// The table of `level`, which must be supported (simdLevelSupported).
const PrunedSearchKernels& prunedSearchKernels(common::SimdLevel level);
/// Plain C++, one row at a time.
const PrunedSearchKernels& plainPrunedSearchKernels();

}  // namespace ir_terrain::learning
