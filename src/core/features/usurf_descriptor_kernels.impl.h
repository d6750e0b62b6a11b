// The descriptor's kernel, compiled once per SIMD level (usurf_descriptor_kernels.h); include
// only from a unit that included ../common/simd_mode.h first.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "usurf_descriptor_kernels.h"

namespace ir_terrain::features {
namespace IR_TERRAIN_SIMD_NAMESPACE {
namespace {

// Haar half side in units of the scale s (see the header for why not 1).
constexpr float kHaarHalfSide = 1.65f;

// v, rounded to float: the compiler cannot fuse its product into a following add. A fused
// x + k d would move samples across pixel borders at the levels and targets with FMA.
inline float rounded(float v) {
  asm("" : "+m"(v));
  return v;
}

// Left corner of a box of side h whose centre is the pixel corner nearest to sample position p
// (ties to the right), clamped so that the box lies in [0, extent).
inline int boxStart(float p, int half, int h, int extent) {
  int c0 = static_cast<int>(std::floor(p + 1.0f)) - half;
  if (c0 < 0) c0 = 0;
  if (c0 > extent - h) c0 = extent - h;
  return c0;
}

// Haar responses of the box of side h whose top-left table entry is column c of `top` (the
// rows mid and bottom are half and h table rows below); signs as in the header.
template <typename Sum>
inline void haarAt(const Sum* top, const Sum* mid, const Sum* bottom, int c, int half, int h,
                   float& dx, float& dy) {
  using S = std::make_signed_t<Sum>;
  const Sum a = top[c], b = top[c + half], e = top[c + h];
  const Sum f = mid[c], g = mid[c + h];
  const Sum p = bottom[c], q = bottom[c + half], t = bottom[c + h];
  dx = static_cast<float>(static_cast<S>((t - e) - Sum(2) * (q - b) + (p - a)));
  dy = static_cast<float>(static_cast<S>((t - p) - Sum(2) * (g - f) + (e - a)));
}

// The kernel: plain loops for the auto-vectoriser (the AVX2 level was 15 % faster than the
// baseline on graf1).
template <int N, typename Sum>
void describeKeypoints(const DescribeJob<Sum>& job) {
  constexpr int M = kSamplesPerSubregion * N;
  constexpr int MP = (M + 7) / 8 * 8;  // padded to whole 8-lane vectors
  static_assert(MP <= USurfDescriptor::kPaddedSamples, "padding");
  const RowTaps& taps = *job.row_taps;
  int cols[M], rows[M];
  float dx[MP] = {}, dy[MP] = {};
  for (size_t o = 0; o < job.count; ++o) {
    const int p = job.order[o];
    const cv::KeyPoint& kp = job.keypoints[p];
    float* out = job.out + static_cast<size_t>(p) * job.out_step;
    if (job.max_side < 2) {
      std::fill(out, out + 4 * N * N, 0.0f);
      continue;
    }
    // Sample geometry: left / top corners of the Haar boxes of sample columns k and rows l.
    const float s = 1.2f * kp.size / 9.0f;
    const float d = 20.0f * s / static_cast<float>(M);
    const int h =
        std::min(2 * std::max(1, static_cast<int>(std::lround(kHaarHalfSide * s))), job.max_side);
    const int half = h / 2;
    for (int k = 0; k < M; ++k) {
      const float off = rounded((static_cast<float>(k) - 0.5f * static_cast<float>(M - 1)) * d);
      cols[k] = boxStart(kp.pt.x + off, half, h, job.width);
      rows[k] = boxStart(kp.pt.y + off, half, h, job.height);
    }
    // Sample rows pooled into subregion rows: acc[channel][subregion row][sample column],
    // channels (dx, dy, |dx|, |dy|).
    float acc[4][N][MP] = {};
    for (int l = 0; l < M; ++l) {
      const Sum* top = job.table + static_cast<size_t>(rows[l]) * job.stride;
      const Sum* mid = top + static_cast<size_t>(half) * job.stride;
      const Sum* bottom = top + static_cast<size_t>(h) * job.stride;
      for (int k = 0; k < M; ++k) haarAt(top, mid, bottom, cols[k], half, h, dx[k], dy[k]);
      const float w0 = taps.w0[l], w1 = taps.w1[l];
      float* x0 = acc[0][taps.first[l]];
      float* y0 = acc[1][taps.first[l]];
      float* ax0 = acc[2][taps.first[l]];
      float* ay0 = acc[3][taps.first[l]];
      for (int k = 0; k < MP; ++k) {
        x0[k] += w0 * dx[k];
        y0[k] += w0 * dy[k];
        ax0[k] += w0 * std::abs(dx[k]);
        ay0[k] += w0 * std::abs(dy[k]);
      }
      if (taps.second[l] != taps.first[l]) {
        float* x1 = acc[0][taps.second[l]];
        float* y1 = acc[1][taps.second[l]];
        float* ax1 = acc[2][taps.second[l]];
        float* ay1 = acc[3][taps.second[l]];
        for (int k = 0; k < MP; ++k) {
          x1[k] += w1 * dx[k];
          y1[k] += w1 * dy[k];
          ax1[k] += w1 * std::abs(dx[k]);
          ay1[k] += w1 * std::abs(dy[k]);
        }
      }
    }
    // Pool the sample columns into the subregion columns (8 partial sums per value, so that the
    // loops vectorise without reassociating floats); normalise.
    float flat[4 * N * N];
    float norm2 = 0.0f;
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c)
        for (int ch = 0; ch < 4; ++ch) {
          const float* w = job.column_weights[c];
          const float* a = acc[ch][r];
          float part[8] = {};
          for (int j = 0; j < MP; j += 8)
            for (int t = 0; t < 8; ++t) part[t] += w[j + t] * a[j + t];
          const float v = ((part[0] + part[1]) + (part[2] + part[3])) +
                          ((part[4] + part[5]) + (part[6] + part[7]));
          flat[4 * (N * r + c) + ch] = v;
          norm2 += v * v;
        }
    const float inv = norm2 > 0.0f ? 1.0f / std::sqrt(norm2) : 0.0f;
    for (int i = 0; i < 4 * N * N; ++i) out[i] = flat[i] * inv;
  }
}

}  // namespace

extern const USurfDescriptorKernels kUSurfDescriptorKernels;
const USurfDescriptorKernels kUSurfDescriptorKernels = {
    describeKeypoints<3, uint32_t>, describeKeypoints<4, uint32_t>, describeKeypoints<3, int64_t>,
    describeKeypoints<4, int64_t>};

}  // namespace IR_TERRAIN_SIMD_NAMESPACE
}  // namespace ir_terrain::features
