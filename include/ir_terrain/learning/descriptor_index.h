// Nearest-neighbour search over descriptor rows (Euclidean distance), on OpenCV's FLANN:
// randomised k-d trees with a bounded number of leaf checks (approximate, but exact enough
// for classification and editing, and milliseconds instead of seconds for 1,500 queries
// against 40,000 descriptors). The trees are built from a fixed seed, so results repeat.
#pragma once

#include <functional>
#include <memory>

#include <opencv2/core.hpp>
#include <opencv2/flann.hpp>

namespace ir_terrain::learning {

struct DescriptorIndexParams {
  int trees = 4;    ///< randomised k-d trees, in [1, 16]
  int checks = 64;  ///< leaves visited per query, in [1, 100000]; more is slower and more exact
  void validate() const;  ///< throws InvalidParameter naming the field and value
};

class DescriptorIndex {
 public:
  explicit DescriptorIndex(const DescriptorIndexParams& params = {});

  /// Indexes the rows of `descriptors` (CV_32F, kept by reference: do not modify them).
  void build(const cv::Mat& descriptors);
  bool empty() const { return size_ == 0; }
  int size() const { return size_; }

  /// The k nearest rows of every query row: indices (CV_32S) and Euclidean distances (CV_32F),
  /// both queries.rows x k, nearest first. k is capped at size().
  void knn(const cv::Mat& queries, int k, cv::Mat& indices, cv::Mat& distances) const;

  const DescriptorIndexParams& params() const { return params_; }

 private:
  DescriptorIndexParams params_;
  cv::Mat data_;
  std::unique_ptr<cv::flann::Index> index_;
  int size_ = 0;
};

/// For every row, how many of its k nearest other rows (itself excluded) carry its own label.
/// `labels` has one entry per row. `progress` (optional) is told the rows done so far, a block
/// of rows at a time.
std::vector<int> countSameClassNeighbours(
    const DescriptorIndex& index, const cv::Mat& descriptors, const std::vector<int>& labels, int k,
    const std::function<void(int done, int total)>& progress = {});

}  // namespace ir_terrain::learning
