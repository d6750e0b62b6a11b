// How well the terrain classes separate in descriptor space, as the method analyses it: the
// mean Euclidean distance between descriptors within each class and between each pair of
// classes, for the whole training set, for its dense subsets (features whose k nearest
// neighbours all share their class, k = 3 and k = 5) and for the rest; and a PCA of the
// descriptors to two components for scatter plots.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/offline/training/training_set.h"

namespace ir_terrain::offline::training {

struct SeparationParams {
  /// Mean distances are computed over all pairs of at most this many features per class, drawn
  /// at random (seeded) when a class has more; 0 = all features.
  int max_samples_per_class = 3000;
  std::uint32_t seed = 1;
  std::vector<int> dense_k = {3, 5};
};

struct SeparationTable {
  std::string subset;     ///< "all", "dense3", "rest3", "dense5", "rest5"
  std::vector<int> size;  ///< features per class, index = label - 1
  /// distance[a][b]: mean distance between classes a and b (a == b: within the class);
  /// NaN where a class has too few features.
  std::vector<std::vector<double>> distance;

  int total() const;  ///< features in the subset
};

struct SeparationAnalysis {
  common::ClassSet classes;  ///< the training set's
  std::vector<SeparationTable> tables;
  /// Membership of each training feature in each subset, parallel to `tables`.
  std::vector<std::vector<bool>> members;
  cv::Mat projection;  ///< CV_32F, N x 2: every training feature on the first two components
  std::array<double, 2> explained_variance{};  ///< share of the total variance per component
};

SeparationAnalysis analyzeSeparation(const TrainingSet& set, const SeparationParams& params = {});

/// The tables as aligned text (for the terminal) and as CSV (one row per subset and pair).
std::string formatSeparationTables(const SeparationAnalysis& analysis);
std::string separationCsv(const SeparationAnalysis& analysis);

/// A scatter plot of the projection of one subset, coloured by class, with axes and a legend.
cv::Mat drawPcaScatter(const SeparationAnalysis& analysis, size_t table_index,
                       const std::vector<int>& labels, int size_px = 640);

}  // namespace ir_terrain::offline::training
