// What every feature classifier of the project promises: for each descriptor row, a membership
// per terrain class in [0, 1] (column c is the class of label value c + 1 in the model's class
// set, class_set.h), from which segmentation builds labels.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "ir_terrain/common/name_table.h"

namespace ir_terrain::learning {

/// The three classifiers of the method: nearest neighbour, and the MLP trained by RPROP or by
/// Levenberg-Marquardt.
enum class ClassifierKind { kNearestNeighbor, kMlpRprop, kMlpLm };

/// Their names in model files (field `type`) and on the command line (--classifier). In the
/// header, so that those edges can word their own messages with the accepted names.
inline constexpr common::NameTable<ClassifierKind, 3> kClassifierKindNames = {{
    {ClassifierKind::kNearestNeighbor, "nn"},
    {ClassifierKind::kMlpRprop, "mlp-rprop"},
    {ClassifierKind::kMlpLm, "mlp-lm"},
}};

/// "nn", "mlp-rprop" or "mlp-lm".
const char* toString(ClassifierKind kind);
/// The inverse of toString; throws InvalidParameter naming the text and the accepted names.
ClassifierKind classifierKindFromString(const std::string& text);

class TerrainClassifier {
 public:
  virtual ~TerrainClassifier() = default;

  virtual ClassifierKind kind() const = 0;
  /// toString(kind()): "nn", "mlp-rprop" or "mlp-lm".
  std::string type() const { return toString(kind()); }
  /// Columns a descriptor must have.
  virtual int descriptorSize() const = 0;
  /// Classes it tells apart: the columns of its memberships.
  virtual int classCount() const = 0;
  /// `descriptors`: CV_32F, N x descriptorSize(); `memberships`: CV_32F, N x classCount().
  /// Throws InvalidInput for descriptors of another width or type.
  virtual void classify(const cv::Mat& descriptors, cv::Mat& memberships) const = 0;
};

}  // namespace ir_terrain::learning
