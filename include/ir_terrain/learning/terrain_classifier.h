// What every feature classifier of the project promises: for each descriptor row, a membership
// per terrain class in [0, 1] (column c is class c + 1), from which segmentation builds labels.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace ir_terrain::learning {

class TerrainClassifier {
 public:
  virtual ~TerrainClassifier() = default;

  /// "nn", "mlp-rprop" or "mlp-lm".
  virtual std::string type() const = 0;
  /// Columns a descriptor must have.
  virtual int descriptorSize() const = 0;
  /// `descriptors`: CV_32F, N x descriptorSize(); `memberships`: CV_32F, N x kNumClasses.
  /// Throws InvalidInput for descriptors of another width or type.
  virtual void classify(const cv::Mat& descriptors, cv::Mat& memberships) const = 0;
};

}  // namespace ir_terrain::learning
