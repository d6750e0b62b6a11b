#include "ir_terrain/learning/mlp_classifier.h"

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::learning {

MlpClassifier::MlpClassifier(Mlp mlp, ClassifierKind kind, int epochs, double best_validation_mse)
    : mlp_(std::move(mlp)),
      kind_(kind),
      epochs_(epochs),
      best_validation_mse_(best_validation_mse) {
  if (kind_ != ClassifierKind::kMlpRprop && kind_ != ClassifierKind::kMlpLm) {
    throw common::InvalidParameter(std::string("MLP classifier of kind '") + toString(kind_) +
                                   "': must be mlp-rprop or mlp-lm");
  }
  if (mlp_.outputSize() < common::ClassSet::kMinClasses ||
      mlp_.outputSize() > common::ClassSet::kMaxClasses) {
    throw common::InvalidParameter("MLP output layer has " + std::to_string(mlp_.outputSize()) +
                                   " units: a terrain classifier needs one per class (" +
                                   std::to_string(common::ClassSet::kMinClasses) + "-" +
                                   std::to_string(common::ClassSet::kMaxClasses) + ")");
  }
}

void MlpClassifier::classify(const cv::Mat& descriptors, cv::Mat& memberships) const {
  if (descriptors.empty()) {  // a frame without features
    memberships.create(0, classCount(), CV_32F);
    return;
  }
  if (descriptors.type() != CV_32F ||
      (descriptors.rows > 0 && descriptors.cols != descriptorSize())) {
    throw common::InvalidInput("MLP classifier: descriptors must be CV_32F with " +
                               std::to_string(descriptorSize()) + " columns, got " +
                               std::to_string(descriptors.cols));
  }
  mlp_.predict(descriptors, memberships);
}

}  // namespace ir_terrain::learning
