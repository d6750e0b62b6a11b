#include "ir_terrain/features/usurf_descriptor.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "../common/cpu_clones.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::features {

namespace {

constexpr int kSamplesPerSubregion = 5;
// Haar side and Gaussian sigma in units of the scale s (see the header for why not 2 and 3.3).
constexpr float kHaarHalfSide = 1.65f;
constexpr double kGaussianSigma = 6.6;

// Makes `m` a rows x cols CV_32F matrix, reusing its buffer when possible.
void prepareOutput(cv::Mat& m, int rows, int cols) {
  if (m.type() == CV_32F && m.dims == 2 && m.cols == cols && m.isContinuous() && m.data) {
    const size_t capacity = static_cast<size_t>(m.datalimit - m.datastart) / m.step[0];
    if (static_cast<size_t>(rows) > capacity) m.reserve(rows + rows / 2 + 16);
    m.resize(rows);
  } else {
    m.create(rows, cols, CV_32F);
  }
}

// Left corner of a box of side h whose centre is the pixel corner nearest to sample position p
// (ties to the right), clamped so that the box lies in [0, extent).
inline int boxStart(float p, int half, int h, int extent) {
  int c0 = static_cast<int>(std::floor(p + 1.0f)) - half;
  if (c0 < 0) c0 = 0;
  if (c0 > extent - h) c0 = extent - h;
  return c0;
}

// Everything the kernel reads and writes for one describe() call.
template <typename Sum>
struct DescribeJob {
  const Sum* table;
  size_t stride;
  int width, height;
  int max_side;  // largest even box side inside the image
  const cv::KeyPoint* keypoints;
  const int* order;  // visiting order of the keypoints
  size_t count;
  const RowTaps* row_taps;
  const float (*column_weights)[USurfDescriptor::kPaddedSamples];
  float* out;  // row i of the descriptors at out + i * out_step
  size_t out_step;
};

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

// The kernel: plain loops for the auto-vectoriser, inlined into the CPU clones below (see
// cpu_clones.h; the x86-64-v3 version was 15 % faster than the baseline one on graf1).
template <int N, typename Sum>
__attribute__((always_inline)) inline void describeKeypoints(const DescribeJob<Sum>& job) {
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
      const float off = (static_cast<float>(k) - 0.5f * static_cast<float>(M - 1)) * d;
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

IR_TERRAIN_CPU_CLONES void describe3(const DescribeJob<uint32_t>& job) {
  describeKeypoints<3>(job);
}
IR_TERRAIN_CPU_CLONES void describe4(const DescribeJob<uint32_t>& job) {
  describeKeypoints<4>(job);
}
IR_TERRAIN_CPU_CLONES void describe3(const DescribeJob<int64_t>& job) {
  describeKeypoints<3>(job);
}
IR_TERRAIN_CPU_CLONES void describe4(const DescribeJob<int64_t>& job) {
  describeKeypoints<4>(job);
}

}  // namespace

void USurfDescriptorParams::validate() const {
  if (subregions != 3 && subregions != 4)
    throw common::InvalidParameter(
        "USurfDescriptorParams.subregions = " + std::to_string(subregions) +
        ": must be 3 (36 values) or 4 (64 values)");
}

USurfDescriptor::USurfDescriptor(const USurfDescriptorParams& params) : params_(params) {
  params_.validate();
  n_ = params_.subregions;
  const int m = kSamplesPerSubregion * n_;
  // The 2-D Gaussian is separable: each axis carries exp(-t^2 / (2 sigma^2)), t and sigma in
  // samples (sigma = kGaussianSigma s / d with d = 20 s / m).
  const double sigma = kGaussianSigma * m / 20.0;
  const double centre = 0.5 * (m - 1);
  std::vector<float> w(static_cast<size_t>(n_) * m, 0.0f);  // w[c * m + k]
  for (int k = 0; k < m; ++k) {
    const double t = k - centre;
    const float g = static_cast<float>(std::exp(-t * t / (2.0 * sigma * sigma)));
    // Position in subregion units, subregion c centred at u = c.
    const double u = (k + 0.5) / kSamplesPerSubregion - 0.5;
    const int c0 = static_cast<int>(std::floor(u));
    const float f = static_cast<float>(u - c0);
    if (c0 >= 0) w[static_cast<size_t>(c0) * m + k] = (1.0f - f) * g;
    if (c0 + 1 <= n_ - 1) w[static_cast<size_t>(c0 + 1) * m + k] = f * g;
  }
  for (int l = 0; l < m; ++l) {
    int first = -1, second = -1;
    for (int r = 0; r < n_; ++r)
      if (w[static_cast<size_t>(r) * m + l] > 0.0f) (first < 0 ? first : second) = r;
    if (first < 0) first = 0;  // cannot happen (every sample lies in a subregion)
    row_taps_.first[l] = first;
    row_taps_.w0[l] = w[static_cast<size_t>(first) * m + l];
    row_taps_.second[l] = second < 0 ? first : second;
    row_taps_.w1[l] = second < 0 ? 0.0f : w[static_cast<size_t>(second) * m + l];
  }
  for (int c = 0; c < n_; ++c)
    for (int k = 0; k < m; ++k) column_weights_[c][k] = w[static_cast<size_t>(c) * m + k];
}

void USurfDescriptor::describe(const IntegralImage& integral,
                               const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  prepareOutput(descriptors, static_cast<int>(keypoints.size()), size());
  if (keypoints.empty()) return;
  if (integral.empty())
    throw common::InvalidInput("USurfDescriptor::describe: empty integral image with " +
                               std::to_string(keypoints.size()) + " keypoints");
  if (integral.storage() == IntegralImage::Storage::kUInt32)
    describeImpl<uint32_t>(integral, keypoints, descriptors);
  else
    describeImpl<int64_t>(integral, keypoints, descriptors);
}

template <typename Sum>
void USurfDescriptor::describeImpl(const IntegralImage& integral,
                                   const std::vector<cv::KeyPoint>& keypoints,
                                   cv::Mat& descriptors) {
  const int width = integral.width();
  // Visit the keypoints top to bottom: neighbouring windows share cache lines of the table.
  order_.resize(keypoints.size());
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  std::sort(order_.begin(), order_.end(), [&](int a, int b) {
    return keypoints[a].pt.y < keypoints[b].pt.y ||
           (keypoints[a].pt.y == keypoints[b].pt.y && a < b);
  });
  DescribeJob<Sum> job{integral.table<Sum>(),
                       static_cast<size_t>(integral.stride()),
                       width,
                       integral.height(),
                       std::min(width, integral.height()) & ~1,
                       keypoints.data(),
                       order_.data(),
                       keypoints.size(),
                       &row_taps_,
                       column_weights_,
                       descriptors.ptr<float>(0),
                       descriptors.step1()};
  if (n_ == 3)
    describe3(job);
  else
    describe4(job);
}

}  // namespace ir_terrain::features
