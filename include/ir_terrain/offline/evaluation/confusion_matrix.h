// Counts of (true class, predicted class) pairs over the label values 0..N of a class set, where
// a prediction of 0 means unknown. Truth 0 (unlabelled) is not counted; a prediction that is no
// class counts as unknown.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::offline::evaluation {

class ConfusionMatrix {
 public:
  /// Empty counts over `classes` (the method's three by default).
  explicit ConfusionMatrix(common::ClassSet classes = common::ClassSet::method());

  const common::ClassSet& classes() const { return classes_; }
  void add(int truth, int predicted, std::int64_t count = 1);
  /// Adds every labelled pixel of two CV_8UC1 label images of the same size.
  void addImages(const cv::Mat& truth, const cv::Mat& predicted);
  /// Adds another matrix's counts; throws InvalidInput if it counts other classes.
  void merge(const ConfusionMatrix& other);

  /// 0 for values outside 0..N.
  std::int64_t count(int truth, int predicted) const;
  std::int64_t total() const;
  /// Correct / total (unknown predictions count as wrong).
  double accuracy() const;
  /// Share of the true class `truth` predicted correctly.
  double recall(int truth) const;

  /// Rows: true class; columns: predicted class (unknown first), counts and row shares.
  std::string format() const;
  /// Picture of the row-normalised matrix with counts, for people.
  cv::Mat draw(const std::string& title, int cell_px = 110) const;

 private:
  int size() const { return classes_.size() + 1; }  ///< rows and columns, unknown included
  std::int64_t& at(int truth, int predicted) { return counts_[truth * size() + predicted]; }
  std::int64_t at(int truth, int predicted) const { return counts_[truth * size() + predicted]; }
  std::int64_t rowTotal(int truth) const;

  common::ClassSet classes_;
  std::vector<std::int64_t> counts_;  ///< (N + 1) x (N + 1), row-major
};

}  // namespace ir_terrain::offline::evaluation
