// The descriptor's kernel, one table per SIMD level (simd_level.h): compiled from
// usurf_descriptor_kernels.impl.h by usurf_descriptor_kernels_baseline.cpp and, on x86-64,
// usurf_descriptor_kernels_avx2.cpp. Plain loops for the auto-vectoriser; the levels' values may
// differ in the last bits (fused multiply-adds).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ir_terrain/common/simd_level.h"
#include "ir_terrain/features/usurf_descriptor.h"

namespace ir_terrain::features {

/// Samples per subregion side (the header's 5 x 5).
constexpr int kSamplesPerSubregion = 5;

/// Everything the kernel reads and writes for one describe() call.
template <typename Sum>
struct DescribeJob {
  const Sum* table;
  size_t stride;
  int width, height;
  int max_side;  ///< largest even box side inside the image
  const cv::KeyPoint* keypoints;
  const int* order;  ///< visiting order of the keypoints
  size_t count;
  const RowTaps* row_taps;
  const float (*column_weights)[USurfDescriptor::kPaddedSamples];
  float* out;  ///< row i of the descriptors at out + i * out_step
  size_t out_step;
};

/// describeN: the 4 N^2 values of every keypoint of the job, N subregions per side.
struct USurfDescriptorKernels {
  void (*describe3_32)(const DescribeJob<uint32_t>& job);
  void (*describe4_32)(const DescribeJob<uint32_t>& job);
  void (*describe3_64)(const DescribeJob<int64_t>& job);
  void (*describe4_64)(const DescribeJob<int64_t>& job);
};

namespace kernels_baseline {
extern const USurfDescriptorKernels kUSurfDescriptorKernels;
}
namespace kernels_avx2 {
extern const USurfDescriptorKernels kUSurfDescriptorKernels;
}

/// The table of `level`, which must be supported (simdLevelSupported).
const USurfDescriptorKernels& usurfDescriptorKernels(common::SimdLevel level);

}  // namespace ir_terrain::features
