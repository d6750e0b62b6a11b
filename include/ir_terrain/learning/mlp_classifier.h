// The MLP as a terrain classifier: the output layer (sigmoid units) is the membership vector.
#pragma once

#include <string>

#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/learning/terrain_classifier.h"

namespace ir_terrain::learning {

class MlpClassifier : public TerrainClassifier {
 public:
  /// `kind` is kMlpRprop or kMlpLm (the trainer); throws InvalidParameter for kNearestNeighbor
  /// and for an output layer of fewer than two units (one per class).
  MlpClassifier(Mlp mlp, ClassifierKind kind, int epochs = 0, double best_validation_mse = 0);

  ClassifierKind kind() const override { return kind_; }
  int descriptorSize() const override { return mlp_.inputSize(); }
  int classCount() const override { return mlp_.outputSize(); }
  void classify(const cv::Mat& descriptors, cv::Mat& memberships) const override;

  const Mlp& mlp() const { return mlp_; }
  int epochs() const { return epochs_; }
  double bestValidationMse() const { return best_validation_mse_; }

 private:
  Mlp mlp_;
  ClassifierKind kind_;
  int epochs_;
  double best_validation_mse_;
};

}  // namespace ir_terrain::learning
