// Counts of (true class, predicted class) pairs over labels 0..kNumClasses, where a prediction
// of 0 means unknown. Truth 0 (unlabelled) is not counted.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "ir_terrain/common/terrain_class.h"

namespace ir_terrain::offline::evaluation {

class ConfusionMatrix {
 public:
  void add(int truth, int predicted, std::int64_t count = 1);
  /// Adds every labelled pixel of two CV_8UC1 label images of the same size.
  void addImages(const cv::Mat& truth, const cv::Mat& predicted);
  void merge(const ConfusionMatrix& other);

  std::int64_t count(int truth, int predicted) const { return counts_[truth][predicted]; }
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
  std::array<std::array<std::int64_t, common::kNumClasses + 1>, common::kNumClasses + 1> counts_{};
};

}  // namespace ir_terrain::offline::evaluation
