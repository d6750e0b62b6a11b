// Labelled features for training: U-SURF features of hand-labelled (or simulated) frames, each
// given the class under its centre, then edited so that features lying among another class's
// features are dropped (Wilson editing on the k nearest neighbours in descriptor space).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/dataset/dataset.h"

namespace ir_terrain::offline::training {

struct TrainingSet {
  common::ClassSet classes;              ///< what the labels are: the dataset's class set
  cv::Mat descriptors;                   ///< CV_32F, one row per feature
  std::vector<int> labels;               ///< 1..classes.size(), one per row
  std::vector<cv::KeyPoint> keypoints;   ///< where each feature was found
  std::vector<int> frame;                ///< index into `frame_names`, one per row
  std::vector<std::string> frame_names;  ///< frames the set was extracted from

  int size() const { return descriptors.rows; }
  /// Features per class, index = label - 1.
  std::vector<int> countPerClass() const;
  /// The rows whose `keep` flag is set, in order.
  TrainingSet subset(const std::vector<bool>& keep) const;
};

struct ExtractionParams {
  features::USurfParams features;  ///< the detector, selection and descriptor settings
  /// Drop a feature whose support (a disc of radius support_radius_scale * s around it, s the
  /// feature's scale) holds less than this share of its own class; 0 keeps every feature.
  double min_label_purity = 0.0;
  double support_radius_scale = 5.0;  ///< 5 s: the inner half of the 20 s descriptor window
  void validate() const;              ///< throws InvalidParameter naming the field and value
};

/// Progress of a long step: `done` of `total` (frames, features) so far.
using ProgressCallback = std::function<void(int done, int total)>;

/// Extracts the labelled features of `frames` of a dataset, labelled with its class set.
/// Unlabelled features (label 0 under the centre) are skipped. Throws FileFormatError for a missing
/// or malformed frame.
TrainingSet extractTrainingSet(const offline::dataset::Dataset& dataset,
                               const std::vector<std::string>& frames,
                               const ExtractionParams& params,
                               const ProgressCallback& progress = {});

/// Labelled features of one frame (the work of extractTrainingSet for one image); label values
/// are those of out.classes.
void extractLabelledFeatures(features::USurf& usurf, const cv::Mat& image, const cv::Mat& labels,
                             const ExtractionParams& params, int frame, TrainingSet& out);

struct EditingParams {
  int k = 5;  ///< neighbours looked at, in [1, 50]
  int min_agreeing =
      3;  ///< dropped when fewer of its k neighbours share its class (Wilson: a majority)
  void validate() const;
};

struct EditingReport {
  std::vector<int> before, after;  ///< features per class, index = label - 1
};

/// At most `max_features` of the set's features (all when it has no more), drawn at random
/// (seeded) from each class in proportion to its size, so that every class keeps its share (and
/// a class with features keeps at least one). For trainers whose cost grows with the features
/// (Levenberg-Marquardt: linearly per epoch) at the method's scale of thousands of frames.
TrainingSet sampleTrainingSet(const TrainingSet& set, int max_features, std::uint32_t seed);

/// Wilson editing: keeps the features of which at least min_agreeing of the k nearest other
/// features (Euclidean, in descriptor space) share the class.
TrainingSet editTrainingSet(const TrainingSet& set, const EditingParams& params,
                            EditingReport* report = nullptr, const ProgressCallback& progress = {});

}  // namespace ir_terrain::offline::training
