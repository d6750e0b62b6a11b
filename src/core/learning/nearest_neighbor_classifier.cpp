#include "ir_terrain/learning/nearest_neighbor_classifier.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::learning {

namespace {

constexpr common::NameTable<NeighborSearch, 2> kNeighborSearchNames = {{
    {NeighborSearch::kExact, "exact"},
    {NeighborSearch::kFlann, "flann"},
}};

}  // namespace

NeighborSearch neighborSearchFromName(const std::string& name) {
  if (const auto search = common::findNamed(kNeighborSearchNames, name)) return *search;
  throw common::InvalidParameter("neighbour search '" + name + "': expected " +
                                 common::listOfNames(kNeighborSearchNames));
}

std::string neighborSearchName(NeighborSearch search) {
  return common::nameOf(kNeighborSearchNames, search);
}

void NearestNeighborParams::validate() const {
  common::requireRange("NearestNeighborParams", "k", k, 1, 50);
  common::requireParameter(sigma_factor > 0 && std::isfinite(sigma_factor), "NearestNeighborParams",
                           "sigma_factor", sigma_factor, "must be finite and > 0");
  pruned.validate();
  index.validate();
}

NearestNeighborClassifier::NearestNeighborClassifier(const NearestNeighborParams& params)
    : params_(params), pruned_(params.pruned), flann_(params.index) {
  params_.validate();
}

namespace {

void checkTrainingSet(const cv::Mat& descriptors, const std::vector<int>& labels, int class_count) {
  common::requireClassCount("nearest-neighbour training set", class_count);
  if (descriptors.type() != CV_32F || descriptors.rows < 2) {
    throw common::InvalidInput(
        "nearest-neighbour training set: need at least 2 CV_32F descriptors");
  }
  if (static_cast<int>(labels.size()) != descriptors.rows) {
    throw common::InvalidInput("nearest-neighbour training set: " + std::to_string(labels.size()) +
                               " labels for " + std::to_string(descriptors.rows) + " descriptors");
  }
  for (int l : labels) {
    if (l < 1 || l > class_count) {
      throw common::InvalidInput("nearest-neighbour training set: label " + std::to_string(l) +
                                 " is not a terrain class (1-" + std::to_string(class_count) + ")");
    }
  }
}

}  // namespace

void NearestNeighborClassifier::buildIndex() {
  if (params_.search == NeighborSearch::kExact) {
    pruned_.build(descriptors_);
  } else {
    flann_.build(descriptors_);
  }
}

void NearestNeighborClassifier::knn(const cv::Mat& queries, int k, cv::Mat& indices,
                                    cv::Mat& distances) const {
  if (params_.search == NeighborSearch::kExact) {
    pruned_.knn(queries, k, indices, distances);
  } else {
    flann_.knn(queries, k, indices, distances);
  }
}

void NearestNeighborClassifier::restore(const cv::Mat& descriptors, const std::vector<int>& labels,
                                        int class_count, double typical_distance) {
  checkTrainingSet(descriptors, labels, class_count);
  if (!(typical_distance > 0 && std::isfinite(typical_distance))) {
    throw common::InvalidInput("nearest-neighbour typical distance must be finite and > 0");
  }
  descriptors_ = descriptors.clone();
  labels_ = labels;
  class_count_ = class_count;
  typical_distance_ = typical_distance;
  buildIndex();
}

void NearestNeighborClassifier::train(const cv::Mat& descriptors, const std::vector<int>& labels,
                                      int class_count, const cv::Mat& training_features) {
  checkTrainingSet(descriptors, labels, class_count);
  const cv::Mat& reference = training_features.empty() ? descriptors : training_features;
  if (reference.type() != CV_32F || reference.cols != descriptors.cols) {
    throw common::InvalidInput("nearest-neighbour training features must be CV_32F with " +
                               std::to_string(descriptors.cols) + " columns");
  }
  descriptors_ = descriptors.clone();
  labels_ = labels;
  class_count_ = class_count;
  buildIndex();
  // d0: median distance from each training feature to its nearest prototype other than itself
  // (the first neighbour at a distance > 0: exact duplicates say nothing about the spread).
  cv::Mat indices, distances;
  knn(reference, 2, indices, distances);
  std::vector<float> nearest;
  nearest.reserve(reference.rows);
  for (int i = 0; i < indices.rows; ++i) {
    for (int j = 0; j < indices.cols; ++j) {
      const float d = distances.at<float>(i, j);
      if (indices.at<int>(i, j) >= 0 && d > 0) {
        nearest.push_back(d);
        break;
      }
    }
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
  if (!trained()) throw common::InvalidInput("nearest-neighbour classifier used before training");
  if (descriptors.empty()) {  // a frame without features
    memberships.create(0, class_count_, CV_32F);
    return;
  }
  if (descriptors.type() != CV_32F ||
      (descriptors.rows > 0 && descriptors.cols != descriptorSize())) {
    throw common::InvalidInput("nearest-neighbour classifier: descriptors must be CV_32F with " +
                               std::to_string(descriptorSize()) + " columns, got " +
                               std::to_string(descriptors.cols) + " (type " +
                               std::to_string(descriptors.type()) + ")");
  }
  memberships.create(descriptors.rows, class_count_, CV_32F);
  memberships.setTo(0);
  cv::Mat indices, distances;
  knn(descriptors, params_.k, indices, distances);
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
