#include "ir_terrain/features/usurf_descriptor.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include <opencv2/core/hal/intrin.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain {

namespace {

constexpr int kSamplesPerSubregion = 5;
constexpr int kMaxSamples = 4 * kSamplesPerSubregion;  // M for the largest N (4)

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

// Haar responses of the M x M samples (M = 5N) of one window, pooled along the rows into the N
// subregion rows: col_acc[kMaxSamples * r + k] += sum over sample rows l of w(l, r) *
// (dx, dy, |dx|, |dy|)(k, l). Sample row l has non-zero weight in at most two subregion rows,
// rows.first[l] and rows.first[l] + 1 (weights rows.w0[l], rows.w1[l]; w1 = 0 and the same
// subregion when there is only one). Row-major traversal reads the table rows sequentially.
template <int N, typename Sum>
void sampleWindow(const Sum* table, const int* cols, const size_t* rows, const RowTaps& taps,
                  cv::v_float32x4* col_acc) {
  using S = std::make_signed_t<Sum>;
  constexpr int M = kSamplesPerSubregion * N;
  // Clears the sign bit of lanes 2 and 3: (dx, dy, dx, dy) -> (dx, dy, |dx|, |dy|).
  const cv::v_float32x4 abs_mask =
      cv::v_reinterpret_as_f32(cv::v_uint32x4(0xffffffffu, 0xffffffffu, 0x7fffffffu, 0x7fffffffu));
  for (int r = 0; r < N; ++r)
    for (int k = 0; k < M; ++k) col_acc[kMaxSamples * r + k] = cv::v_setzero_f32();
  for (int l = 0; l < M; ++l) {
    const Sum* r0 = table + rows[l];
    const Sum* r1 = table + rows[M + l];
    const Sum* r2 = table + rows[2 * M + l];
    const cv::v_float32x4 w0 = cv::v_setall_f32(taps.w0[l]), w1 = cv::v_setall_f32(taps.w1[l]);
    cv::v_float32x4* acc0 = col_acc + kMaxSamples * taps.first[l];
    cv::v_float32x4* acc1 = col_acc + kMaxSamples * taps.second[l];
    for (int k = 0; k < M; ++k) {
      const int c0 = cols[k], c1 = cols[M + k], c2 = cols[2 * M + k];
      const Sum a = r0[c0], b = r0[c1], c = r0[c2];
      const Sum dd = r1[c0], f = r1[c2];
      const Sum g = r2[c0], hh = r2[c1], kk = r2[c2];
      const float dx = static_cast<float>(static_cast<S>(kk - c + g - a - Sum(2) * (hh - b)));
      const float dy = static_cast<float>(static_cast<S>(kk - g + c - a - Sum(2) * (f - dd)));
      const cv::v_float32x4 v = cv::v_float32x4(dx, dy, dx, dy) & abs_mask;
      acc0[k] = cv::v_fma(w0, v, acc0[k]);
      acc1[k] = cv::v_fma(w1, v, acc1[k]);
    }
  }
}

}  // namespace

void USurfDescriptorParams::validate() const {
  if (subregions != 3 && subregions != 4)
    throw InvalidParameter("USurfDescriptorParams.subregions = " + std::to_string(subregions) +
                           ": must be 3 (36 values) or 4 (64 values)");
}

USurfDescriptor::USurfDescriptor(const USurfDescriptorParams& params) : params_(params) {
  params_.validate();
  n_ = params_.subregions;
  const int m = kSamplesPerSubregion * n_;
  // sigma = 3.3 s in pixels = 3.3 s / d samples = 3.3 M / 20 samples; the 2-D Gaussian is
  // separable, so each axis carries exp(-t^2 / (2 sigma^2)).
  const double sigma = 3.3 * m / 20.0;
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
  taps_.resize(n_);
  for (int c = 0; c < n_; ++c) {
    Taps& t = taps_[c];
    t.begin = m;
    t.end = 0;
    for (int k = 0; k < m; ++k)
      if (w[static_cast<size_t>(c) * m + k] > 0.0f) {
        t.begin = std::min(t.begin, k);
        t.end = k + 1;
      }
    for (int k = t.begin; k < t.end; ++k) t.w[k - t.begin] = w[static_cast<size_t>(c) * m + k];
  }
}

void USurfDescriptor::describe(const IntegralImage& integral,
                               const std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  prepareOutput(descriptors, static_cast<int>(keypoints.size()), size());
  if (keypoints.empty()) return;
  if (integral.empty())
    throw InvalidInput("USurfDescriptor::describe: empty integral image with " +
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
  const Sum* table = integral.table<Sum>();
  const int width = integral.width(), height = integral.height();
  const size_t stride = static_cast<size_t>(integral.stride());
  const int n = n_, m = kSamplesPerSubregion * n_, dim = size();
  const int max_side = std::min(width, height) & ~1;  // largest even box side inside the image

  int cols[3 * kMaxSamples];
  size_t rows[3 * kMaxSamples];
  cv::v_float32x4 col_acc[4 * kMaxSamples];

  // Visit the keypoints top to bottom: neighbouring windows share cache lines of the table.
  std::vector<int>& order = order_;
  order.resize(keypoints.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return keypoints[a].pt.y < keypoints[b].pt.y ||
           (keypoints[a].pt.y == keypoints[b].pt.y && a < b);
  });
  // Sample geometry of a keypoint: box columns cols[k], cols[m + k], cols[2m + k] (left, middle,
  // right edge) and row offsets rows[l], rows[m + l], rows[2m + l] (top, middle, bottom).
  auto geometry = [&](const cv::KeyPoint& kp, int* cols_out, size_t* rows_out) {
    const float s = 1.2f * kp.size / 9.0f;
    const float d = 20.0f * s / static_cast<float>(m);
    int h = 2 * std::max(1, static_cast<int>(std::lround(s)));
    if (h > max_side) h = max_side;
    const int half = h / 2;
    for (int k = 0; k < m; ++k) {
      const float off = (static_cast<float>(k) - 0.5f * static_cast<float>(m - 1)) * d;
      const int c0 = boxStart(kp.pt.x + off, half, h, width);
      cols_out[k] = c0;
      cols_out[m + k] = c0 + half;
      cols_out[2 * m + k] = c0 + h;
      const int r0 = boxStart(kp.pt.y + off, half, h, height);
      rows_out[k] = static_cast<size_t>(r0) * stride;
      rows_out[m + k] = static_cast<size_t>(r0 + half) * stride;
      rows_out[2 * m + k] = static_cast<size_t>(r0 + h) * stride;
    }
  };
  for (size_t o = 0; o < order.size(); ++o) {
    const int p = order[o];
    float* out = descriptors.ptr<float>(p);
    if (max_side < 2) {
      std::fill(out, out + dim, 0.0f);
      continue;
    }
    geometry(keypoints[p], cols, rows);
    if (n == 3)
      sampleWindow<3, Sum>(table, cols, rows, row_taps_, col_acc);
    else
      sampleWindow<4, Sum>(table, cols, rows, row_taps_, col_acc);
    // Pool the columns into the subregions.
    cv::v_float32x4 acc[16];
    for (int r = 0; r < n; ++r) {
      const cv::v_float32x4* col = col_acc + kMaxSamples * r;
      for (int c = 0; c < n; ++c) {
        const Taps& t = taps_[c];
        cv::v_float32x4 s0 = cv::v_setzero_f32(), s1 = cv::v_setzero_f32();
        int k = t.begin;
        for (; k + 1 < t.end; k += 2) {
          s0 = cv::v_fma(cv::v_setall_f32(t.w[k - t.begin]), col[k], s0);
          s1 = cv::v_fma(cv::v_setall_f32(t.w[k + 1 - t.begin]), col[k + 1], s1);
        }
        if (k < t.end) s0 = cv::v_fma(cv::v_setall_f32(t.w[k - t.begin]), col[k], s0);
        acc[n * r + c] = s0 + s1;
      }
    }
    float flat[4 * 16];
    for (int e = 0; e < n * n; ++e) cv::v_store(flat + 4 * e, acc[e]);
    double norm2 = 0.0;
    for (int i = 0; i < dim; ++i) norm2 += static_cast<double>(flat[i]) * flat[i];
    const float inv = norm2 > 0.0 ? static_cast<float>(1.0 / std::sqrt(norm2)) : 0.0f;
    for (int i = 0; i < dim; ++i) out[i] = flat[i] * inv;
  }
}

}  // namespace ir_terrain
