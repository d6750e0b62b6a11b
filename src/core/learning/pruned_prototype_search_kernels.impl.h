// The pruned k-NN search's kernels, compiled once per SIMD level
// (pruned_prototype_search_kernels.h); include only from a unit that included
// ../common/simd_mode.h first. A block of 8 rows is 8 / kWidth vectors (two at 128 bits, one at
// 256); the four blocks of a group are handled side by side, each with its own accumulators:
// one chain of dependent instructions would wait on their latency.
#pragma once

#include <cstddef>
#include <limits>

#include "pruned_prototype_search_kernels.h"

namespace ir_terrain::learning {
namespace IR_TERRAIN_SIMD_NAMESPACE {
namespace {

constexpr int kWidth = cv::v_float32::nlanes;
static_assert(kLanes % kWidth == 0, "a block is whole vectors");
constexpr int kPerBlock = kLanes / kWidth;           // vectors per block
constexpr int kPerGroup = kGroupBlocks * kPerBlock;  // vectors per group
constexpr float kInf = std::numeric_limits<float>::infinity();

// Rows j with values[j] <= limit as bits, vector v of a group giving bits v kWidth and up.
// Ordered comparisons with NaN are false.
inline unsigned groupMask(const cv::v_float32* values, const cv::v_float32& limit) {
  unsigned mask = 0;
  for (int v = 0; v < kPerGroup; ++v)
    mask |= static_cast<unsigned>(cv::v_signmask(values[v] <= limit)) << (v * kWidth);
  return mask;
}

void boundGroups(const float* lanes, const float* lane_norms, int groups, int m,
                 const float* minus_2q, float q_norm, float* partial, float* group_min, int* best) {
  const cv::v_float32 vq_norm = cv::vx_setall_f32(q_norm), inf = cv::vx_setall_f32(kInf);
  alignas(64) static const int kLaneIndex[16] = {0, 1, 2,  3,  4,  5,  6,  7,
                                                 8, 9, 10, 11, 12, 13, 14, 15};
  const cv::v_int32 lane_index = cv::vx_load(kLaneIndex);
  cv::v_float32 best_value[kPerBlock];
  cv::v_int32 best_row[kPerBlock];
  for (int h = 0; h < kPerBlock; ++h) {
    best_value[h] = inf;
    best_row[h] = cv::vx_setall_s32(-1);
  }
  const size_t block_size = static_cast<size_t>(m) * kLanes;
  for (int g = 0; g < groups; ++g) {
    const int b = g * kGroupBlocks;
    const float* p = lanes + b * block_size;
    cv::v_float32 acc[kPerGroup];  // acc[block kPerBlock + h]: lanes h kWidth.. of the block
    for (int v = 0; v < kPerGroup; ++v)
      acc[v] = cv::vx_load(lane_norms + b * kLanes + v * kWidth) + vq_norm;
    for (int d = 0; d < m; ++d) {
      const float* pd = p + d * kLanes;
      for (int h = 0; h < kPerBlock; ++h) {
        const cv::v_float32 w = cv::vx_load(minus_2q + d * kLanes + h * kWidth);
        for (int k = 0; k < kGroupBlocks; ++k) {
          cv::v_float32& a = acc[k * kPerBlock + h];
          a = cv::v_fma(w, cv::vx_load(pd + k * block_size + h * kWidth), a);
        }
      }
    }
    for (int v = 0; v < kPerGroup; ++v) cv::v_store(partial + b * kLanes + v * kWidth, acc[v]);
    for (int h = 0; h < kPerBlock; ++h) {
      // A select, not v_min: NEON's min is NaN when either operand is, and padding is NaN.
      cv::v_float32 lane_min = inf;
      for (int k = 0; k < kGroupBlocks; ++k) {
        const cv::v_float32& a = acc[k * kPerBlock + h];
        lane_min = cv::v_select(a < lane_min, a, lane_min);
      }
      cv::v_store(group_min + g * kLanes + h * kWidth, lane_min);
    }
    if (!best) continue;
    for (int k = 0; k < kGroupBlocks; ++k) {
      for (int h = 0; h < kPerBlock; ++h) {
        const cv::v_float32& a = acc[k * kPerBlock + h];
        const cv::v_float32 better = a < best_value[h];
        best_value[h] = cv::v_select(better, a, best_value[h]);
        const cv::v_int32 rows = cv::vx_setall_s32((b + k) * kLanes + h * kWidth) + lane_index;
        best_row[h] = cv::v_select(cv::v_reinterpret_as_s32(better), rows, best_row[h]);
      }
    }
  }
  if (best) {
    for (int h = 0; h < kPerBlock; ++h) cv::v_store(best + h * kWidth, best_row[h]);
  }
}

unsigned extendGroup(const float* rest, const float* rest_norms, int stages, const StageTerms& q,
                     const float* start, float limit) {
  const cv::v_float32 vlimit = cv::vx_setall_f32(limit);
  const size_t block_size = static_cast<size_t>(stages) * kStageDims * kLanes;
  cv::v_float32 acc[kPerGroup];
  for (int v = 0; v < kPerGroup; ++v) acc[v] = cv::vx_load(start + v * kWidth);
  unsigned mask = groupMask(acc, vlimit);
  for (int s = 0; s < stages && mask; ++s) {
    const cv::v_float32 q_norm = cv::vx_setall_f32(q.norm[s]);
    for (int k = 0; k < kGroupBlocks; ++k) {
      for (int h = 0; h < kPerBlock; ++h) {
        const cv::v_float32 n = cv::vx_load(rest_norms + (k * stages + s) * kLanes + h * kWidth);
        acc[k * kPerBlock + h] = acc[k * kPerBlock + h] + (n + q_norm);
      }
    }
    const float* p = rest + s * kStageDims * kLanes;
    for (int e = 0; e < kStageDims; ++e) {
      const cv::v_float32 w = cv::vx_setall_f32(q.minus_2q[s * kStageDims + e]);
      for (int k = 0; k < kGroupBlocks; ++k) {
        for (int h = 0; h < kPerBlock; ++h) {
          cv::v_float32& a = acc[k * kPerBlock + h];
          a = cv::v_fma(w, cv::vx_load(p + k * block_size + e * kLanes + h * kWidth), a);
        }
      }
    }
    mask = groupMask(acc, vlimit);
  }
  return mask;
}

int nextGroup(const float* group_min, int group, int groups, float limit) {
  const cv::v_float32 vlimit = cv::vx_setall_f32(limit);
  for (; group < groups; ++group) {
    const float* g = group_min + group * kLanes;
    cv::v_float32 any = cv::vx_load(g) <= vlimit;
    for (int h = 1; h < kPerBlock; ++h) any = any | (cv::vx_load(g + h * kWidth) <= vlimit);
    if (cv::v_check_any(any)) return group;
  }
  return groups;
}

float squaredDistance(const float* a, const float* b, int n) {
  cv::v_float32 sum = cv::vx_setzero_f32();
  for (int i = 0; i < n; i += kWidth) {
    const cv::v_float32 t = cv::vx_load(a + i) - cv::vx_load(b + i);
    sum = cv::v_fma(t, t, sum);
  }
  return cv::v_reduce_sum(sum);
}

// A plain loop for the auto-vectoriser: 1,296 multiply-adds per query for 36 columns, about a
// tenth of a query's time at the SSE2 baseline.
void toAxes(const float* x, const float* axes_by_column, const float* mean_in_axes, int dims,
            float* out) {
  for (int r = 0; r < dims; ++r) out[r] = -mean_in_axes[r];
  for (int d = 0; d < dims; ++d) {
    const float* column = axes_by_column + static_cast<size_t>(d) * dims;
    for (int r = 0; r < dims; ++r) out[r] += x[d] * column[r];
  }
}

}  // namespace

extern const PrunedSearchKernels kPrunedSearchKernels;
const PrunedSearchKernels kPrunedSearchKernels = {boundGroups, extendGroup, nextGroup,
                                                  squaredDistance, toAxes};

}  // namespace IR_TERRAIN_SIMD_NAMESPACE
}  // namespace ir_terrain::learning
