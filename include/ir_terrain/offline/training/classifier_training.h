// Trains any of the three terrain classifiers on a training set: the one entry point that the
// `train` command, the tests and the benchmarks share.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/learning/terrain_classifier.h"
#include "ir_terrain/offline/evaluation/confusion_matrix.h"
#include "ir_terrain/offline/training/condensing.h"
#include "ir_terrain/offline/training/levenberg_marquardt_trainer.h"
#include "ir_terrain/offline/training/mlp_training.h"
#include "ir_terrain/offline/training/rprop_trainer.h"
#include "ir_terrain/offline/training/training_set.h"

namespace ir_terrain::offline::training {

struct ClassifierTrainingParams {
  learning::ClassifierKind classifier = learning::ClassifierKind::kMlpLm;
  learning::NearestNeighborParams nn;
  bool condense = true;  ///< nn: keep only the prototypes that condensing chooses
  CondensingParams condensing;
  std::vector<int> hidden_layers = {40, 20};  ///< the method's 36-40-20-3
  RpropParams rprop;
  LevenbergMarquardtParams lm;
  TrainingOptions options;  ///< epochs, early stopping, seed (MLPs)
  void validate() const;    ///< throws InvalidParameter naming the field and value
};

/// Trains the classifier named by params.classifier. For the MLPs, `report` receives the epochs
/// and `on_epoch` is called after each one; for the NN, `condensing` receives the prototypes per
/// class (when params.condense is set) and `on_condensing` its progress.
std::shared_ptr<learning::TerrainClassifier> trainClassifier(
    const TrainingSet& set, const ClassifierTrainingParams& params,
    const EpochCallback& on_epoch = {}, TrainingReport* report = nullptr,
    CondensingReport* condensing = nullptr, const CondensingProgress& on_condensing = {});

/// Feature-level scores: each feature of `set` is given the class of its largest membership
/// and counted against its label.
offline::evaluation::ConfusionMatrix scoreFeatures(const learning::TerrainClassifier& classifier,
                                                   const TrainingSet& set);

}  // namespace ir_terrain::offline::training
