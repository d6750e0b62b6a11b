// Nearest-neighbour classifier over prototype descriptors (the training features, or the ones
// condensing kept: condensing.h), with a strength that falls with the distance. For a query with
// neighbours j = 1..k at Euclidean distances d_j:
//
//   membership_c = (1 / k) * sum_j [label_j == c] * exp(-d_j^2 / (2 (sigma_factor * d0)^2))
//
// where d0 is the typical distance from a training feature to its nearest prototype: the median
// over the training features of the distance to the nearest prototype other than the feature
// itself (without condensing, the nearest other training feature). A query as close to its
// prototype as training features usually are gets a strength exp(-1 / (2 sigma_factor^2)) (0.80
// for the default 1.5); one twice as far, 0.41.
//
// The neighbours come from the pruned search of pruned_prototype_search.h (the default; exact,
// or with a row budget per query, the default, nearly so) or from FLANN's randomised k-d trees
// (descriptor_index.h: approximate; what version 1 models used).
// On the default drive the exact search is the faster of the two even over all 47,041 edited
// features (doc/benchmarks.md).
#pragma once

#include <string>
#include <vector>

#include "ir_terrain/learning/descriptor_index.h"
#include "ir_terrain/learning/pruned_prototype_search.h"
#include "ir_terrain/learning/terrain_classifier.h"

namespace ir_terrain::learning {

/// kExact: the pruned prototype search, named "exact" in model files and on the command line
/// (exact without a row budget); kFlann: FLANN's randomised k-d trees.
enum class NeighborSearch { kExact, kFlann };

/// "exact" or "flann"; throws InvalidParameter naming the text for anything else.
NeighborSearch neighborSearchFromName(const std::string& name);
std::string neighborSearchName(NeighborSearch search);

struct NearestNeighborParams {
  int k = 1;                  ///< neighbours that vote, in [1, 50]
  double sigma_factor = 1.5;  ///< width of the strength's Gaussian in units of d0, > 0
  NeighborSearch search = NeighborSearch::kExact;
  /// For search = kExact. A classifier stops each query after 1,500 rows (row_budget): on the
  /// default drive that costs 0.11 points of held-out accuracy and takes about 0.7 of the exact
  /// search's time (doc/benchmarks.md); row_budget 0 makes it exact.
  PrunedSearchParams pruned = {/*bound_dims=*/10, /*row_budget=*/1500, /*use_simd=*/true};
  DescriptorIndexParams index;  ///< FLANN's, for search = kFlann
  void validate() const;        ///< throws InvalidParameter naming the field and value
};

class NearestNeighborClassifier : public TerrainClassifier {
 public:
  explicit NearestNeighborClassifier(const NearestNeighborParams& params = {});

  /// Stores the prototypes (copied, labels 1..class_count) and builds the index. d0 is measured
  /// from the rows of `training_features` (the whole training set the prototypes were chosen
  /// from), or from the prototypes themselves when it is empty.
  void train(const cv::Mat& descriptors, const std::vector<int>& labels, int class_count,
             const cv::Mat& training_features = cv::Mat());
  /// Restores a trained classifier (model files): no measuring, d0 as stored.
  void restore(const cv::Mat& descriptors, const std::vector<int>& labels, int class_count,
               double typical_distance);

  ClassifierKind kind() const override { return ClassifierKind::kNearestNeighbor; }
  int descriptorSize() const override { return descriptors_.cols; }
  int classCount() const override { return class_count_; }
  bool trained() const { return !descriptors_.empty(); }
  void classify(const cv::Mat& descriptors, cv::Mat& memberships) const override;

  const NearestNeighborParams& params() const { return params_; }
  const cv::Mat& descriptors() const { return descriptors_; }
  const std::vector<int>& labels() const { return labels_; }
  double typicalDistance() const { return typical_distance_; }
  /// The strength given to a neighbour at distance d.
  double strength(double distance) const;

 private:
  void buildIndex();
  void knn(const cv::Mat& queries, int k, cv::Mat& indices, cv::Mat& distances) const;

  NearestNeighborParams params_;
  cv::Mat descriptors_;
  std::vector<int> labels_;
  PrunedPrototypeSearch pruned_;
  DescriptorIndex flann_;
  double typical_distance_ = 1.0;
  int class_count_ = 0;
};

}  // namespace ir_terrain::learning
