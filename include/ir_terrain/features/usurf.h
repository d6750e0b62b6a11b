// U-SURF: Fast-Hessian detection + feature selection + upright SURF descriptor.
//
//   USurf usurf(params);                        // validates, throws InvalidParameter
//   usurf.detectAndDescribe(image, kps, desc);  // per frame
//
// Input: CV_8UC1, CV_16UC1 (e.g. thermal counts) or CV_8UC3 (BGR, converted to gray), read as
// intensities in [0, 1] of the type's full range (see integral_image.h). Any other type, or an
// empty image, throws InvalidInput naming the type. Images too small for the filters give fewer
// octaves or no keypoints; a constant image gives no keypoints.
// Output: keypoints as documented in fast_hessian.h, ordered as documented in grid_selection.h;
// descriptors CV_32F, one row per keypoint (same index), layout in usurf_descriptor.h.
// Thread safety: one instance per thread (an instance owns mutable buffers); no global state.
// Allocation: none per frame once the buffers have grown (same image size, caller reuses its
// keypoint vector and descriptor matrix).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/features/fast_hessian.h"
#include "ir_terrain/features/grid_selection.h"
#include "ir_terrain/features/integral_image.h"
#include "ir_terrain/features/usurf_descriptor.h"

namespace ir_terrain::features {

struct USurfParams {
  FastHessianParams detector;
  GridSelectionParams selection;
  USurfDescriptorParams descriptor;

  /// Validates all members; throws InvalidParameter naming the field and value.
  void validate() const;
};

class USurf {
 public:
  explicit USurf(const USurfParams& params = USurfParams());

  /// Detection and selection only.
  void detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints);

  /// Detection, selection and description; descriptors.rows == keypoints.size().
  void detectAndDescribe(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                         cv::Mat& descriptors);

  /// Describes given keypoints (e.g. from detect()) of `image`.
  void describe(const cv::Mat& image, const std::vector<cv::KeyPoint>& keypoints,
                cv::Mat& descriptors);

  int descriptorSize() const { return descriptor_.size(); }
  const USurfParams& params() const { return params_; }
  /// Integral image of the last processed frame.
  const IntegralImage& integralImage() const { return integral_; }

 private:
  USurfParams params_;
  IntegralImage integral_;
  FastHessianDetector detector_;
  USurfDescriptor descriptor_;
  std::vector<int> selection_scratch_;
};

}  // namespace ir_terrain::features
