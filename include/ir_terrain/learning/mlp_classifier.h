// The MLP as a terrain classifier: the output layer (sigmoid units) is the membership vector.
#pragma once

#include <string>

#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/learning/terrain_classifier.h"

namespace ir_terrain::learning {

class MlpClassifier : public TerrainClassifier {
 public:
  /// `trainer` is "rprop" or "lm" and names the type ("mlp-rprop", "mlp-lm").
  MlpClassifier(Mlp mlp, std::string trainer, int epochs = 0, double best_validation_mse = 0);

  std::string type() const override { return "mlp-" + trainer_; }
  int descriptorSize() const override { return mlp_.inputSize(); }
  void classify(const cv::Mat& descriptors, cv::Mat& memberships) const override;

  const Mlp& mlp() const { return mlp_; }
  const std::string& trainer() const { return trainer_; }
  int epochs() const { return epochs_; }
  double bestValidationMse() const { return best_validation_mse_; }

 private:
  Mlp mlp_;
  std::string trainer_;
  int epochs_;
  double best_validation_mse_;
};

}  // namespace ir_terrain::learning
