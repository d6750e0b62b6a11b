// A trained terrain model: the classifier, the feature settings it was trained with (a model is
// only valid for descriptors computed the same way), the class names and a training summary.
//
// Model files are OpenCV FileStorage YAML (add .gz to the name for a compressed file), one
// versioned format for all three classifiers:
//
//   format: ir_terrain_model          version: 4 (versions 1 to 3 are read too)
//   type: nn | mlp-rprop | mlp-lm      name: free text (defaults to the type)
//   class_names: [grass, trees, road]  the classes, label values 1..N in this order (class_set.h)
//   class_colors: [r, g, b, ...]       a display colour per class
//   class_ground: [1, 0, 1]            1 for a class on the ground (the tracker's scale)
//   features: {hessian_threshold, octaves, layers_per_octave, initial_sampling_step,
//              grid_selection, cell_size_px, max_features, subregions, descriptor_size}
//   training: {dataset, split, frames, extracted: [per class], kept: [per class], seconds,
//              min_label_purity, editing_k, editing_min_agreeing, condensing_margin,
//              held_out_split, held_out_accuracy}
//   nn:  {k, sigma_factor, search: exact | flann, bound_dims, row_budget, trees, checks,
//         typical_distance, descriptors, labels}
//   mlp: {layer_sizes, weights, input_mean, input_scale, epochs, best_validation_mse}
//
// Version 2 added training.condensing_margin (-1: not condensed), nn.search and nn.bound_dims;
// a version 1 file is read as not condensed, searched by FLANN. Version 3 added nn.row_budget
// (0: exact); a version 2 file is read with 0. Version 4 added class_colors and class_ground and
// lets class_names be any class set (2 to 16 classes; training counts, NN labels and the MLP's
// output layer follow it); a file of versions 1-3 holds the method's three classes.
//
// loadModel() checks every field and refuses, with a message naming the file and the field,
// a file that is truncated, of another format or version, inconsistent (sizes that disagree,
// labels out of range) or holding non-finite numbers.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/learning/terrain_classifier.h"

namespace ir_terrain::learning {

constexpr int kModelFormatVersion = 4;
constexpr int kOldestModelFormatVersion = 1;  ///< the oldest version loadModel() still reads

struct TrainingSummary {
  std::string dataset;
  std::string split;
  int frames = 0;
  std::vector<int> extracted;     ///< features per class before editing
  std::vector<int> kept;          ///< after editing (and --max-features): what it trained on
  double condensing_margin = -1;  ///< nn: margin of condensing; -1 if not condensed
  double seconds = 0;             ///< training time (extraction excluded)
  double min_label_purity = 0;
  int editing_k = 0;
  int editing_min_agreeing = 0;
  /// Feature-level accuracy (0-1) on held_out_split when the model was made; -1 if not measured.
  double held_out_accuracy = -1;
  std::string held_out_split;
};

struct TerrainModel {
  std::string name;
  /// What the classifier's membership columns are; saveModel() refuses a classifier of another
  /// class count.
  common::ClassSet classes;
  features::USurfParams features;
  TrainingSummary training;
  std::shared_ptr<TerrainClassifier> classifier;

  std::string type() const { return classifier ? classifier->type() : ""; }
};

/// Throws InvalidInput "<owner>: the classifier tells N classes apart but the model names M"
/// unless the classifier's memberships are one per class of `model.classes` (it must have one).
void requireClassifierOfItsClasses(const TerrainModel& model, const std::string& owner);

/// Writes the model; throws FileFormatError naming the file if it cannot be written.
void saveModel(const std::string& path, const TerrainModel& model);

/// Reads and checks a model file; throws FileFormatError naming the file and the field.
TerrainModel loadModel(const std::string& path);

}  // namespace ir_terrain::learning
