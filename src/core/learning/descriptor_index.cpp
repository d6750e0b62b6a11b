#include "ir_terrain/learning/descriptor_index.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::learning {

void DescriptorIndexParams::validate() const {
  common::requireRange("DescriptorIndexParams", "trees", trees, 1, 16);
  common::requireRange("DescriptorIndexParams", "checks", checks, 1, 100000);
}

DescriptorIndex::DescriptorIndex(const DescriptorIndexParams& params) : params_(params) {
  params_.validate();
}

void DescriptorIndex::build(const cv::Mat& descriptors) {
  if (descriptors.type() != CV_32F || descriptors.rows == 0) {
    throw common::InvalidInput("DescriptorIndex: descriptors must be a non-empty CV_32F matrix");
  }
  data_ = descriptors.isContinuous() ? descriptors : descriptors.clone();
  size_ = data_.rows;
  // OpenCV's FLANN shuffles and picks split dimensions with the calling thread's cv::theRNG():
  // seed it for the build, so that the same data give the same trees (and answers) on every
  // run, and give the caller's generator back untouched.
  const cv::RNG caller_rng = cv::theRNG();
  cv::theRNG() = cv::RNG(20260101u);
  index_ = std::make_unique<cv::flann::Index>(data_, cv::flann::KDTreeIndexParams(params_.trees),
                                              cvflann::FLANN_DIST_L2);
  cv::theRNG() = caller_rng;
}

void DescriptorIndex::knn(const cv::Mat& queries, int k, cv::Mat& indices,
                          cv::Mat& distances) const {
  if (!index_) throw common::InvalidInput("DescriptorIndex: knn() before build()");
  if (queries.type() != CV_32F || queries.cols != data_.cols) {
    throw common::InvalidInput("DescriptorIndex: queries must be CV_32F with " +
                               std::to_string(data_.cols) + " columns, got " +
                               std::to_string(queries.cols));
  }
  k = std::max(1, std::min(k, size_));
  if (queries.rows == 0) {
    indices.create(0, k, CV_32S);
    distances.create(0, k, CV_32F);
    return;
  }
  index_->knnSearch(queries, indices, distances, k, cv::flann::SearchParams(params_.checks));
  // FLANN's L2 returns squared distances.
  cv::sqrt(distances, distances);
}

std::vector<int> countSameClassNeighbours(
    const DescriptorIndex& index, const cv::Mat& descriptors, const std::vector<int>& labels, int k,
    const std::function<void(int done, int total)>& progress) {
  CV_Assert(static_cast<int>(labels.size()) == descriptors.rows);
  // In blocks of rows, each searched as one batch: the same neighbours, with progress between.
  constexpr int kBlock = 65536;
  std::vector<int> same(labels.size(), 0);
  for (int first = 0; first < descriptors.rows; first += kBlock) {
    const int end = std::min(descriptors.rows, first + kBlock);
    cv::Mat indices, distances;
    index.knn(descriptors.rowRange(first, end), k + 1, indices, distances);
    for (int i = first; i < end; ++i) {
      const int* row = indices.ptr<int>(i - first);
      int seen = 0;
      for (int j = 0; j < indices.cols && seen < k; ++j) {
        if (row[j] == i || row[j] < 0) continue;  // itself, or no neighbour found
        ++seen;
        if (labels[row[j]] == labels[i]) ++same[i];
      }
    }
    if (progress) progress(end, descriptors.rows);
  }
  return same;
}

}  // namespace ir_terrain::learning
