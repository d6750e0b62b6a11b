// Condensing a nearest-neighbour training set to its prototypes: Hart's condensed nearest
// neighbour rule (1968) with an absorption margin, as in Chou, Kuo and Chang's generalised
// condensed nearest neighbour (2006).
//
// The features are visited in a shuffled order (fixed seed); the first one starts the set of
// prototypes. A feature that is not a prototype is absorbed (left out) when the nearest
// prototype of its own class is clearly nearer than the nearest prototype of any other class,
//
//   (1 + margin) * d_own < d_other,
//
// and becomes a prototype otherwise. Passes over the remaining features repeat until one adds
// nothing. With margin 0 this is Hart's rule: the prototypes classify every training feature
// correctly by their nearest prototype, and they lie along the class borders plus one or a few
// inside each cluster. A margin keeps more of the border, which generalises better where classes
// overlap. Run it after editing (training_set.h): editing removes the isolated features of
// another class that condensing would otherwise keep, each as a prototype.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::offline::training {

struct CondensingParams {
  double margin = 0.1;     ///< absorption margin, in [0, 10]; 0 is Hart's rule
  std::uint32_t seed = 1;  ///< order in which the features are visited
  void validate() const;   ///< throws InvalidParameter naming the field and value
};

/// Progress of condensing: of pass `pass` (1, 2, ...), `done` of the `total` features it visits.
using CondensingProgress = std::function<void(int pass, int done, int total)>;

struct CondensingReport {
  std::vector<int> before, after;  ///< features and prototypes per class, index = label - 1
  int passes = 0;
};

/// The rows of `descriptors` (CV_32F, labels 1..class_count, one per row) chosen as prototypes,
/// in increasing order. Exact nearest-prototype searches in an index per class, rebuilt when the
/// prototypes added since cost as much to compare one by one; in later passes a feature is
/// compared only with the prototypes added since its last check.
std::vector<int> condensePrototypes(const cv::Mat& descriptors, const std::vector<int>& labels,
                                    int class_count, const CondensingParams& params,
                                    CondensingReport* report = nullptr,
                                    const CondensingProgress& progress = {});

/// The same rule computed plainly: each feature compared with every prototype, one at a time
/// (what condensePrototypes must give, for tests; n x prototypes x passes comparisons).
std::vector<int> condensePrototypesOneByOne(const cv::Mat& descriptors,
                                            const std::vector<int>& labels, int class_count,
                                            const CondensingParams& params);

}  // namespace ir_terrain::offline::training
