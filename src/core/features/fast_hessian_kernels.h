// The detector's vector kernels, one table per SIMD level (simd_level.h): compiled from
// fast_hessian_kernels.impl.h by fast_hessian_kernels_baseline.cpp and, on x86-64,
// fast_hessian_kernels_avx2.cpp. Every level gives bit-identical results (the units are
// compiled without FMA contraction).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ir_terrain/common/simd_level.h"

namespace ir_terrain::features {

struct FastHessianKernels {
  /// out[j] = det(H) for the samples j in [0, n) of a row segment; p[k] + j is the entry of
  /// filter tap k (see FilterTaps in fast_hessian.cpp) for sample j; norm scales the raw sums.
  void (*hessian_row32)(const uint32_t* const p[32], int n, float norm, float* out);
  void (*hessian_row64)(const int64_t* const p[32], int n, float norm, float* out);
  /// mask[j] = 1 for the samples j in [0, n) of `row` above the threshold and above row[j - 1],
  /// row[j + 1], up[j] and down[j], else 0 (row[-1] and row[n] are read).
  void (*mark_candidates)(const float* row, const float* up, const float* down, int n,
                          float threshold, uint8_t* mask);
  /// Phase copies of `rows` table rows of `stride` entries for sampling step `step`:
  /// buffer[r * row_len + (c mod step) * phase_len + c / step] = table[r * stride + c].
  void (*deinterleave32)(const uint32_t* table, int stride, int rows, int step, uint32_t* buffer,
                         size_t row_len, int phase_len);
  void (*deinterleave64)(const int64_t* table, int stride, int rows, int step, int64_t* buffer,
                         size_t row_len, int phase_len);
};

namespace kernels_baseline {
extern const FastHessianKernels kFastHessianKernels;
}
namespace kernels_avx2 {
extern const FastHessianKernels kFastHessianKernels;
}

/// The table of `level`, which must be supported (simdLevelSupported).
const FastHessianKernels& fastHessianKernels(common::SimdLevel level);

}  // namespace ir_terrain::features
