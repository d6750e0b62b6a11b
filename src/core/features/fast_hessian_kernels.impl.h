// The detector's kernels, compiled once per SIMD level (fast_hessian_kernels.h); include only
// from a unit that included ../common/simd_mode.h first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "fast_hessian_kernels.h"

namespace ir_terrain::features {
namespace IR_TERRAIN_SIMD_NAMESPACE {
namespace {

// det(H) for samples [from, n) of a row segment, one at a time.
template <typename Sum>
void hessianRowScalar(const Sum* const p[32], int from, int n, float norm, float* out) {
  using S = std::make_signed_t<Sum>;
  for (int j = from; j < n; ++j) {
    auto box = [&](int k) { return p[k + 3][j] - p[k + 1][j] - p[k + 2][j] + p[k][j]; };
    auto quad = [&](int a, int c) {  // Dxy square between grid rows a, a+1 and cols c, c+1
      const int k = 16 + 4 * a + c;
      return p[k + 5][j] - p[k + 1][j] - p[k + 4][j] + p[k][j];
    };
    const float dyy = static_cast<float>(static_cast<S>(box(0) - Sum(3) * box(4))) * norm;
    const float dxx = static_cast<float>(static_cast<S>(box(8) - Sum(3) * box(12))) * norm;
    const float dxy =
        static_cast<float>(static_cast<S>(quad(0, 0) + quad(2, 2) - quad(0, 2) - quad(2, 0))) *
        norm;
    out[j] = dxx * dyy - 0.81f * (dxy * dxy);  // rounded as the vector loop
  }
}

// A vector of samples at a time with 32-bit modular integer arithmetic (exact, see
// integral_image.h); the tail one at a time.
void hessianRow32(const uint32_t* const p[32], int n, float norm, float* out) {
  constexpr int kWidth = cv::v_uint32::nlanes;
  const cv::v_float32 vnorm = cv::vx_setall_f32(norm), w = cv::vx_setall_f32(0.81f);
  int j = 0;
  for (; j + kWidth <= n; j += kWidth) {
    auto ld = [&](int k) { return cv::vx_load(p[k] + j); };
    auto box = [&](int k) { return ld(k + 3) - ld(k + 1) - ld(k + 2) + ld(k); };
    auto quad = [&](int a, int c) {
      const int k = 16 + 4 * a + c;
      return ld(k + 5) - ld(k + 1) - ld(k + 4) + ld(k);
    };
    auto tof = [&](const cv::v_uint32& u) {
      return cv::v_cvt_f32(cv::v_reinterpret_as_s32(u)) * vnorm;
    };
    const cv::v_uint32 my = box(4), mx = box(12);
    const cv::v_float32 dyy = tof(box(0) - my - my - my);
    const cv::v_float32 dxx = tof(box(8) - mx - mx - mx);
    const cv::v_float32 dxy = tof(quad(0, 0) + quad(2, 2) - quad(0, 2) - quad(2, 0));
    cv::v_store(out + j, dxx * dyy - w * (dxy * dxy));
  }
  hessianRowScalar<uint32_t>(p, j, n, norm, out);
}

// 64-bit sums (tables too large for 32-bit arithmetic): rare, one sample at a time.
void hessianRow64(const int64_t* const p[32], int n, float norm, float* out) {
  hessianRowScalar<int64_t>(p, 0, n, norm, out);
}

// Plain loop for the auto-vectoriser: the unit's instruction set decides the width.
void markCandidates(const float* row, const float* up, const float* down, int n, float threshold,
                    uint8_t* mask) {
  for (int j = 0; j < n; ++j) {
    const float c = row[j];
    mask[j] = static_cast<uint8_t>((c > threshold) & (c > row[j - 1]) & (c > row[j + 1]) &
                                   (c > up[j]) & (c > down[j]));
  }
}

// dst[phase * phase_len + q] = src[q * kStep + phase] for the `stride` entries of one table row.
template <int kStep, typename Sum>
inline void deinterleave(const Sum* __restrict src, int stride, Sum* __restrict dst,
                         int phase_len) {
  const int groups = stride / kStep;
  for (int q = 0; q < groups; ++q)
    for (int phase = 0; phase < kStep; ++phase)
      dst[static_cast<size_t>(phase) * phase_len + q] = src[q * kStep + phase];
  for (int c = groups * kStep; c < stride; ++c)
    dst[static_cast<size_t>(c % kStep) * phase_len + c / kStep] = src[c];
}

// Steps 2, 4 and 8 (octaves 1 to 3 of step 1) with a constant step: strided loads for the
// auto-vectoriser.
template <typename Sum>
void deinterleaveTable(const Sum* table, int stride, int rows, int step, Sum* buffer,
                       size_t row_len, int phase_len) {
  for (int r = 0; r < rows; ++r) {
    const Sum* src = table + static_cast<size_t>(r) * stride;
    Sum* dst = buffer + static_cast<size_t>(r) * row_len;
    switch (step) {
      case 2:
        deinterleave<2>(src, stride, dst, phase_len);
        break;
      case 4:
        deinterleave<4>(src, stride, dst, phase_len);
        break;
      case 8:
        deinterleave<8>(src, stride, dst, phase_len);
        break;
      default:
        for (int c = 0; c < stride; ++c)
          dst[static_cast<size_t>(c % step) * phase_len + c / step] = src[c];
    }
  }
}

}  // namespace

extern const FastHessianKernels kFastHessianKernels;
const FastHessianKernels kFastHessianKernels = {hessianRow32, hessianRow64, markCandidates,
                                                deinterleaveTable<uint32_t>,
                                                deinterleaveTable<int64_t>};

}  // namespace IR_TERRAIN_SIMD_NAMESPACE
}  // namespace ir_terrain::features
