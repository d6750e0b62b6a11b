// Nearest-neighbour classifier over the training descriptors, with a strength that falls with
// the distance. For a query with neighbours j = 1..k at Euclidean distances d_j:
//
//   membership_c = (1 / k) * sum_j [label_j == c] * exp(-d_j^2 / (2 (sigma_factor * d0)^2))
//
// where d0, the training set's typical nearest-neighbour distance, is the median over the
// training features of the distance to their nearest other training feature. A query as close
// to its neighbour as training features usually are gets a strength exp(-1 / (2 sigma_factor^2))
// (0.80 for the default 1.5); one twice as far, 0.41.
#pragma once

#include <vector>

#include "ir_terrain/learning/descriptor_index.h"
#include "ir_terrain/learning/terrain_classifier.h"

namespace ir_terrain::learning {

struct NearestNeighborParams {
  int k = 1;                  ///< neighbours that vote, in [1, 50]
  double sigma_factor = 1.5;  ///< width of the strength's Gaussian in units of d0, > 0
  DescriptorIndexParams index;
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class NearestNeighborClassifier : public TerrainClassifier {
 public:
  explicit NearestNeighborClassifier(const NearestNeighborParams& params = {});

  /// Stores the training set (copied), builds the index and measures d0.
  void train(const cv::Mat& descriptors, const std::vector<int>& labels);
  /// Restores a trained classifier (model files): no measuring, d0 as stored.
  void restore(const cv::Mat& descriptors, const std::vector<int>& labels, double typical_distance);

  std::string type() const override { return "nn"; }
  int descriptorSize() const override { return descriptors_.cols; }
  void classify(const cv::Mat& descriptors, cv::Mat& memberships) const override;

  const NearestNeighborParams& params() const { return params_; }
  const cv::Mat& descriptors() const { return descriptors_; }
  const std::vector<int>& labels() const { return labels_; }
  double typicalDistance() const { return typical_distance_; }
  /// The strength given to a neighbour at distance d.
  double strength(double distance) const;

 private:
  NearestNeighborParams params_;
  cv::Mat descriptors_;
  std::vector<int> labels_;
  DescriptorIndex index_;
  double typical_distance_ = 1.0;
};

}  // namespace ir_terrain::learning
