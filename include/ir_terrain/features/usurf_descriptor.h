// Upright SURF (U-SURF) descriptor, Bay et al. 2008, without orientation assignment.
//
// For a keypoint at (x, y) with size L, the scale is s = 1.2 * L / 9. With N = subregions:
//  - Window: 20s x 20s, axis-aligned, centred on the keypoint, split into N x N square
//    subregions; each subregion holds 5 x 5 regularly spaced samples, so the window holds
//    M = 5N samples per side with spacing d = 20s / M (d = s for N = 4, d = 4s/3 for N = 3).
//    Sample (k, l) (k = column, l = row, 0..M-1) is at (x + (k - (M-1)/2) d, y + (l - (M-1)/2) d).
//  - At each sample: Haar wavelet responses of side h = 2 * max(1, round(1.65 s)) (about 3.3s)
//    pixels, computed on the integral image (box centre at the pixel corner nearest to the
//    sample, ties to the bottom-right, i.e. box columns [floor(px + 1) - h/2, floor(px + 1) +
//    h/2)):
//      dx = sum(right half) - sum(left half)   (> 0 when intensity increases with x),
//      dy = sum(bottom half) - sum(top half)   (> 0 when intensity increases with y, i.e. DOWN
//                                               the image rows).
//    Both are weighted by a Gaussian of sigma 6.6s centred on the keypoint.
//    Why not the paper's 2s and 3.3s: the original SURF library (Bay et al.'s own code) samples
//    Haar wavelets of side 2 floor(1.65 s) and weights with a Gaussian of two subregion widths
//    (13.2s for 3x3), and both matter for an upright descriptor under rotation. Measured with
//    ir_terrain_descriptor_study (doc/benchmarks.md), 36 values: graffiti precision 0.41 with
//    (2s, 3.3s), 0.62 with (3.3s, 6.6s); 12 images warped by 17 degrees 0.61 and 0.84. Of the
//    sigmas 3.3s, 5s, 6.6s, 8s, 10s, 13.2s and none, 6.6s and 8s were best (within 0.01).
//  - Pooling: in subregion units u = (k + 0.5) / 5 - 0.5 (subregion c is centred at u = c), a
//    sample adds its weighted dx, dy, |dx|, |dy| to the subregions floor(u) and floor(u) + 1 with
//    bilinear weights (1 - frac(u), frac(u)) along each axis (weights to subregions outside the
//    window are dropped). This soft binning (as in SIFT) replaces Bay's hard 5x5 blocks: on the
//    graffiti pair it raised the ratio-test precision from 0.34 to 0.41 (36 values).
//  - Layout: subregions in row-major order (row r = 0 top to N-1 bottom, column c = 0 left to
//    N-1 right); subregion (r, c) occupies elements 4 (r N + c) + {0, 1, 2, 3} =
//    {sum dx, sum dy, sum |dx|, sum |dy|}. Total 4 N^2 values (36 for N = 3, 64 for N = 4).
//  - The vector is normalised to unit L2 length (all zeros if the patch is constant).
//    Hence invariant to a brightness offset and to a contrast gain.
//  - Border: a Haar box that would leave the image is shifted (clamped) to the nearest position
//    inside it, i.e. samples near the border repeat the nearest valid response. No keypoint is
//    dropped: descriptor row i always belongs to keypoints[i].
//  - Arithmetic: Haar sums are exact (integers); weighting and pooling in float. The kernel is
//    compiled per SIMD level (ir_terrain/common/simd_level.h: the baseline, and AVX2 with FMA on
//    x86-64), chosen at run time; their values may differ in the last bits (fused
//    multiply-adds).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/features/integral_image.h"

namespace ir_terrain::features {

/// Pooling weights of the sample rows (implementation detail of USurfDescriptor): sample row l
/// goes to subregion rows first[l] (weight w0[l]) and second[l] (weight w1[l], 0 if none).
struct RowTaps {
  static constexpr int kMaxSamples = 20;  // M for the largest N (4)
  int first[kMaxSamples] = {}, second[kMaxSamples] = {};
  float w0[kMaxSamples] = {}, w1[kMaxSamples] = {};
};

struct USurfDescriptorParams {
  /// Subregions per side: 3 (36 values, default, the method's choice) or 4 (64, standard SURF).
  int subregions = 3;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

class USurfDescriptor {
 public:
  /// Validates the parameters (InvalidParameter).
  explicit USurfDescriptor(const USurfDescriptorParams& params = USurfDescriptorParams());

  /// Number of values per descriptor (4 * subregions^2).
  int size() const { return 4 * n_ * n_; }

  /// descriptors becomes keypoints.size() x size() CV_32F, row i for keypoints[i]. If
  /// `descriptors` is already CV_32F with size() columns it is resized with cv::Mat::resize
  /// (capacity reused, like std::vector); otherwise it is (re)created. Keypoints must come from
  /// (a detector run on) the same image as `integral`; their size must be > 0.
  /// Throws InvalidInput if the integral image is empty while keypoints are given.
  void describe(const IntegralImage& integral, const std::vector<cv::KeyPoint>& keypoints,
                cv::Mat& descriptors);

  const USurfDescriptorParams& params() const { return params_; }

  /// Samples per side M = 5N rounded up to whole 8-lane vectors (implementation detail).
  static constexpr int kPaddedSamples = 24;

 private:
  template <typename Sum>
  void describeImpl(const IntegralImage& integral, const std::vector<cv::KeyPoint>& keypoints,
                    cv::Mat& descriptors);

  USurfDescriptorParams params_;
  int n_ = 3;
  RowTaps row_taps_;
  // Pooling weights along the columns: subregion column c receives sample column k with weight
  // column_weights_[c][k] (bilinear weight x 1-D Gaussian factor; 0 beyond M).
  alignas(32) float column_weights_[4][kPaddedSamples] = {};
  std::vector<int> order_;  // visiting order (work buffer)
};

}  // namespace ir_terrain::features
