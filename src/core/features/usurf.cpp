#include "ir_terrain/features/usurf.h"

namespace ir_terrain::features {

void USurfParams::validate() const {
  detector.validate();
  selection.validate();
  descriptor.validate();
}

USurf::USurf(const USurfParams& params)
    : params_((params.validate(), params)),
      detector_(params.detector),
      descriptor_(params.descriptor) {}

void USurf::detect(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints) {
  integral_.compute(image);
  detector_.detect(integral_, keypoints);
  selectFeatures(params_.selection, integral_.size(), keypoints, selection_scratch_);
}

void USurf::detectAndDescribe(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints,
                              cv::Mat& descriptors) {
  detect(image, keypoints);
  descriptor_.describe(integral_, keypoints, descriptors);
}

void USurf::describe(const cv::Mat& image, const std::vector<cv::KeyPoint>& keypoints,
                     cv::Mat& descriptors) {
  integral_.compute(image);
  descriptor_.describe(integral_, keypoints, descriptors);
}

}  // namespace ir_terrain::features
