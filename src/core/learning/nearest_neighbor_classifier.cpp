#include "ir_terrain/learning/nearest_neighbor_classifier.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/terrain_class.h"

namespace ir_terrain::learning {

void NearestNeighborParams::validate() const {
  if (k < 1 || k > 50) {
    throw InvalidParameter("NearestNeighborParams.k = " + std::to_string(k) +
                           ": must be in [1, 50]");
  }
  if (!(sigma_factor > 0 && std::isfinite(sigma_factor))) {
    throw InvalidParameter("NearestNeighborParams.sigma_factor = " + std::to_string(sigma_factor) +
                           ": must be finite and > 0");
  }
  index.validate();
}

NearestNeighborClassifier::NearestNeighborClassifier(const NearestNeighborParams& params)
    : params_(params), index_(params.index) {
  params_.validate();
}

namespace {

void checkTrainingSet(const cv::Mat& descriptors, const std::vector<int>& labels) {
  if (descriptors.type() != CV_32F || descriptors.rows < 2) {
    throw InvalidInput("nearest-neighbour training set: need at least 2 CV_32F descriptors");
  }
  if (static_cast<int>(labels.size()) != descriptors.rows) {
    throw InvalidInput("nearest-neighbour training set: " + std::to_string(labels.size()) +
                       " labels for " + std::to_string(descriptors.rows) + " descriptors");
  }
  for (int l : labels) {
    if (l < 1 || l > kNumClasses) {
      throw InvalidInput("nearest-neighbour training set: label " + std::to_string(l) +
                         " is not a terrain class (1-" + std::to_string(kNumClasses) + ")");
    }
  }
}

}  // namespace

void NearestNeighborClassifier::restore(const cv::Mat& descriptors, const std::vector<int>& labels,
                                        double typical_distance) {
  checkTrainingSet(descriptors, labels);
  if (!(typical_distance > 0 && std::isfinite(typical_distance))) {
    throw InvalidInput("nearest-neighbour typical distance must be finite and > 0");
  }
  descriptors_ = descriptors.clone();
  labels_ = labels;
  typical_distance_ = typical_distance;
  index_.build(descriptors_);
}

void NearestNeighborClassifier::train(const cv::Mat& descriptors, const std::vector<int>& labels) {
  checkTrainingSet(descriptors, labels);
  descriptors_ = descriptors.clone();
  labels_ = labels;
  index_.build(descriptors_);
  // d0: median distance from each training feature to its nearest other one.
  cv::Mat indices, distances;
  index_.knn(descriptors_, 2, indices, distances);
  std::vector<float> nearest;
  nearest.reserve(descriptors_.rows);
  for (int i = 0; i < indices.rows; ++i) {
    const int j = indices.at<int>(i, 0) == i ? 1 : 0;
    const float d = distances.at<float>(i, j);
    if (d > 0) nearest.push_back(d);  // exact duplicates say nothing about the spread
  }
  if (nearest.empty()) {
    typical_distance_ = 1.0;
  } else {
    std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
    typical_distance_ = nearest[nearest.size() / 2];
  }
}

double NearestNeighborClassifier::strength(double distance) const {
  const double sigma = params_.sigma_factor * typical_distance_;
  return std::exp(-distance * distance / (2 * sigma * sigma));
}

void NearestNeighborClassifier::classify(const cv::Mat& descriptors, cv::Mat& memberships) const {
  if (index_.empty()) throw InvalidInput("nearest-neighbour classifier used before training");
  if (descriptors.empty()) {  // a frame without features
    memberships.create(0, kNumClasses, CV_32F);
    return;
  }
  if (descriptors.type() != CV_32F ||
      (descriptors.rows > 0 && descriptors.cols != descriptorSize())) {
    throw InvalidInput("nearest-neighbour classifier: descriptors must be CV_32F with " +
                       std::to_string(descriptorSize()) + " columns, got " +
                       std::to_string(descriptors.cols) + " (type " +
                       std::to_string(descriptors.type()) + ")");
  }
  memberships.create(descriptors.rows, kNumClasses, CV_32F);
  memberships.setTo(0);
  cv::Mat indices, distances;
  index_.knn(descriptors, params_.k, indices, distances);
  const float inv_k = 1.0f / indices.cols;
  const double sigma = params_.sigma_factor * typical_distance_;
  const double inv_two_sigma2 = 1.0 / (2 * sigma * sigma);
  for (int i = 0; i < indices.rows; ++i) {
    float* m = memberships.ptr<float>(i);
    for (int j = 0; j < indices.cols; ++j) {
      const int n = indices.at<int>(i, j);
      if (n < 0) continue;
      const double d = distances.at<float>(i, j);
      m[labels_[n] - 1] += inv_k * static_cast<float>(std::exp(-d * d * inv_two_sigma2));
    }
  }
}

}  // namespace ir_terrain::learning
