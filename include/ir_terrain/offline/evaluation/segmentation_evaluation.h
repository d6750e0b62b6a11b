// Scores of a predicted label image against ground truth, as in the method's table.
//
// Per image: error = wrongly labelled pixels / ground-truth labelled pixels, where an unknown
// prediction (0) counts as wrong; coverage = labelled pixels predicted as some class / labelled
// pixels; covered error = wrong among the covered pixels / covered pixels. Pixels unlabelled in
// the ground truth (0, e.g. sky) are not scored.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::offline::evaluation {

struct ImageScore {
  std::string frame;
  double error = 0;          ///< share, 0-1
  double coverage = 0;       ///< share, 0-1
  double covered_error = 0;  ///< share, 0-1
  long labelled_pixels = 0;
};

/// Scores one frame; truth and prediction are CV_8UC1 of the same size.
ImageScore scoreSegmentation(const cv::Mat& truth, const cv::Mat& predicted);

/// Mean, sample standard deviation (n - 1), minimum and maximum of the per-image error in
/// percent, with the mean coverage and covered error in percent.
struct ErrorStatistics {
  int images = 0;
  double mean = 0, std = 0, min = 0, max = 0;
  double coverage = 0, covered_error = 0;
};
ErrorStatistics summarizeScores(const std::vector<ImageScore>& scores);

/// The image, the ground truth and the prediction side by side (colour-coded), captioned.
cv::Mat drawSegmentationComparison(const cv::Mat& image, const cv::Mat& truth,
                                   const cv::Mat& predicted, const common::ClassSet& classes,
                                   const std::string& caption);

}  // namespace ir_terrain::offline::evaluation
