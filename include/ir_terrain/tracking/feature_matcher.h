// Frame-to-frame feature matching for tracking. Each feature of the current frame looks for its
// match among the previous frame's features whose *predicted* position (where the previous
// feature is expected in the current frame: its old position at first, the projection of its
// 3-D point with the predicted pose once there is one) lies within search_radius_px of it.
// A match needs the same Laplacian sign (KeyPoint::class_id), a Euclidean descriptor distance
// under max_descriptor_distance, and (mutual) to be the best candidate both ways.
// The predicted positions are bucketed in a grid of cells of the search radius, so the cost is
// about linear in the number of features.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::tracking {

struct MatchingParams {
  double search_radius_px = 24.0;         ///< > 0
  double max_descriptor_distance = 0.35;  ///< unit-length descriptors: in (0, 2]
  bool mutual = true;                     ///< keep only mutual best matches
  void validate() const;                  ///< throws InvalidParameter naming the field and value
};

class FeatureMatcher {
 public:
  explicit FeatureMatcher(const MatchingParams& params = {});

  /// For every current feature, the index of its previous feature or -1. `predicted` holds,
  /// per previous feature, where it is expected in the current frame. Descriptors are CV_32F
  /// rows of equal width; class ids (Laplacian signs) must be equal for a match.
  void match(const std::vector<cv::Point2f>& predicted, const cv::Mat& previous_descriptors,
             const std::vector<int>& previous_class_ids, const std::vector<cv::KeyPoint>& current,
             const cv::Mat& current_descriptors, std::vector<int>& match_of);

  const MatchingParams& params() const { return params_; }
  void setParams(const MatchingParams& params);

 private:
  MatchingParams params_;
  std::vector<int> cell_start_, cell_items_;  // grid of the predicted positions (CSR)
  std::vector<float> best_for_previous_;
  std::vector<int> best_current_of_previous_;
};

}  // namespace ir_terrain::tracking
