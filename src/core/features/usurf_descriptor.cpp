#include "ir_terrain/features/usurf_descriptor.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "ir_terrain/common/errors.h"
#include "usurf_descriptor_kernels.h"

namespace ir_terrain::features {

namespace {

// Gaussian sigma in units of the scale s (see the header for why not 3.3).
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

void runKernel(const USurfDescriptorKernels& kernels, const DescribeJob<uint32_t>& job, int n) {
  (n == 3 ? kernels.describe3_32 : kernels.describe4_32)(job);
}
void runKernel(const USurfDescriptorKernels& kernels, const DescribeJob<int64_t>& job, int n) {
  (n == 3 ? kernels.describe3_64 : kernels.describe4_64)(job);
}

}  // namespace

const USurfDescriptorKernels& usurfDescriptorKernels(common::SimdLevel level) {
#ifdef IR_TERRAIN_AVX2_KERNELS
  if (level == common::SimdLevel::kAvx2) return kernels_avx2::kUSurfDescriptorKernels;
#endif
  (void)level;
  return kernels_baseline::kUSurfDescriptorKernels;
}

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
  const USurfDescriptorKernels& kernels = usurfDescriptorKernels(common::simdLevel());
  runKernel(kernels, job, n_);
}

}  // namespace ir_terrain::features
