// Dense terrain segmentation from classified features, as the method defines it. For a pixel p
// and the features f within radius r of it (distance d_f = |p - x_f| < r, in pixels):
//
//   M_c(p) = (1 / n(p)) * sum_f m_{f,c} * exp(-d_f^2 / (2 sigma^2)),   n(p) = #{f : d_f < r}
//
// i.e. the mean over the features within r of membership times a Gaussian of the distance
// (sigma convention: the Gaussian's standard deviation in pixels, peak value 1). The label is
// the class of the largest M_c(p) if that exceeds the threshold t, else 0 (unknown); pixels
// with no feature within r are unknown. The confidence image holds max_c M_c(p).
//
// Cost: each feature is splatted onto a grid `grid_factor` times coarser than the image (only
// the grid points within r), then the per-class maps are resampled bilinearly to full size:
// O(features * (r / grid_factor)^2 + pixels), never pixels x features. grid_factor = 1
// evaluates the formula exactly at every pixel.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::segmentation {

struct SegmentationParams {
  double radius_px = 40.0;  ///< r: features farther than this do not count, > 0
  double sigma_px = 20.0;   ///< Gaussian standard deviation, > 0
  double threshold = 0.1;   ///< t: smallest winning membership that gives a label, in [0, 1]
  int grid_factor = 8;      ///< splatting grid step in pixels, in [1, 64]
  void validate() const;    ///< throws InvalidParameter naming the field and value
};

struct Segmentation {
  cv::Mat labels;      ///< CV_8UC1, values 0..N (N classes: the memberships' columns)
  cv::Mat confidence;  ///< CV_32FC1, the winning membership, 0 where unknown
};

class MembershipSegmenter {
 public:
  explicit MembershipSegmenter(const SegmentationParams& params = {});

  /// `positions`: feature centres in pixels; `memberships`: CV_32F, positions.size() x N for N
  /// classes (2-16, column c for label value c + 1). Output images have `image_size`.
  void segment(const std::vector<cv::Point2f>& positions, const cv::Mat& memberships,
               const cv::Size& image_size, Segmentation& out);

  /// The formula evaluated directly at every pixel (pixels x features): the reference that
  /// tests compare segment() with.
  static void segmentDirect(const std::vector<cv::Point2f>& positions, const cv::Mat& memberships,
                            const cv::Size& image_size, const SegmentationParams& params,
                            Segmentation& out);

  const SegmentationParams& params() const { return params_; }
  void setParams(const SegmentationParams& params);

 private:
  SegmentationParams params_;
  // Buffers reused frame to frame: coarse sums and counts, coarse and fine memberships, and a
  // feature's Gaussian weight per column of its window.
  cv::Mat accum_, coarse_, fine_;
  std::vector<float> wx_;
};

}  // namespace ir_terrain::segmentation
