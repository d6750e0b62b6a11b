#include "ir_terrain/offline/training/classifier_training.h"

#include <algorithm>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/mlp_classifier.h"

namespace ir_terrain::offline::training {

void ClassifierTrainingParams::validate() const {
  nn.validate();
  condensing.validate();
  for (int units : hidden_layers) {
    if (units < 1 || units > 10000) {
      throw common::InvalidParameter("ClassifierTrainingParams.hidden_layers holds " +
                                     std::to_string(units) + " units: must be in [1, 10000]");
    }
  }
  rprop.validate();
  lm.validate();
  options.validate();
}

std::shared_ptr<learning::TerrainClassifier> trainClassifier(
    const TrainingSet& set, const ClassifierTrainingParams& params, const EpochCallback& on_epoch,
    TrainingReport* report, CondensingReport* condensing, const CondensingProgress& on_condensing) {
  params.validate();
  if (set.size() == 0) throw common::InvalidInput("trainClassifier: the training set is empty");
  if (static_cast<int>(set.labels.size()) != set.size()) {
    throw common::InvalidInput("trainClassifier: " + std::to_string(set.labels.size()) +
                               " labels for " + std::to_string(set.size()) + " features");
  }
  for (int label : set.labels) {
    if (label < 1 || label > set.classes.size()) {
      throw common::InvalidInput("trainClassifier: label " + std::to_string(label) +
                                 " is not a class of " + set.classes.listOfNames() + " (1-" +
                                 std::to_string(set.classes.size()) + ")");
    }
  }
  if (params.classifier == learning::ClassifierKind::kNearestNeighbor) {
    auto nn = std::make_shared<learning::NearestNeighborClassifier>(params.nn);
    if (!params.condense) {
      nn->train(set.descriptors, set.labels, set.classes.size());
      return nn;
    }
    const std::vector<int> rows =
        condensePrototypes(set.descriptors, set.labels, set.classes.size(), params.condensing,
                           condensing, on_condensing);
    std::vector<bool> keep(set.size(), false);
    for (int row : rows) keep[row] = true;
    const TrainingSet prototypes = set.subset(keep);
    nn->train(prototypes.descriptors, prototypes.labels, set.classes.size(), set.descriptors);
    return nn;
  }
  // Squared error against one-hot targets, as in the method: 36-40-20-N for N classes.
  const int class_count = set.classes.size();
  Eigen::MatrixXd X(set.size(), set.descriptors.cols);
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(set.size(), class_count);
  for (int i = 0; i < set.size(); ++i) {
    const float* row = set.descriptors.ptr<float>(i);
    for (int d = 0; d < set.descriptors.cols; ++d) X(i, d) = row[d];
    T(i, set.labels[i] - 1) = 1.0;
  }
  std::vector<int> layers = {set.descriptors.cols};
  layers.insert(layers.end(), params.hidden_layers.begin(), params.hidden_layers.end());
  layers.push_back(class_count);
  learning::Mlp mlp(layers);
  TrainingReport local;
  TrainingReport& r = report ? *report : local;
  if (params.classifier == learning::ClassifierKind::kMlpLm) {
    r = LevenbergMarquardtTrainer(params.lm, params.options).train(mlp, X, T, on_epoch);
  } else {
    r = RpropTrainer(params.rprop, params.options).train(mlp, X, T, on_epoch);
  }
  return std::make_shared<learning::MlpClassifier>(
      std::move(mlp), params.classifier, static_cast<int>(r.epochs.size()), r.best_validation_mse);
}

offline::evaluation::ConfusionMatrix scoreFeatures(const learning::TerrainClassifier& classifier,
                                                   const TrainingSet& set) {
  cv::Mat memberships;
  classifier.classify(set.descriptors, memberships);
  offline::evaluation::ConfusionMatrix confusion(set.classes);
  for (int i = 0; i < set.size(); ++i) {
    const float* m = memberships.ptr<float>(i);
    const int best = static_cast<int>(std::max_element(m, m + memberships.cols) - m);
    confusion.add(set.labels[i], best + 1);
  }
  return confusion;
}

}  // namespace ir_terrain::offline::training
