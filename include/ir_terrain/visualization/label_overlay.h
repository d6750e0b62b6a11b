// Pictures of a segmentation that the nodelet publishes and the tools save: colour-coded label
// maps and translucent overlays on the IR frame, in the colours of the model's class set.
#pragma once

#include <opencv2/core.hpp>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::visualization {

/// Converts any supported frame (8-bit, or 16-bit stretched between its 1st and 99th percentile)
/// to an 8-bit BGR image for display.
cv::Mat toDisplayBgr(const cv::Mat& image);

/// Colour-codes a CV_8UC1 label image into a CV_8UC3 BGR image (unknown is black).
cv::Mat colorizeLabels(const cv::Mat& labels, const common::ClassSet& classes);

/// The image with a translucent colour overlay of the labels (unknown pixels left grey).
cv::Mat overlayLabels(const cv::Mat& image, const cv::Mat& labels, const common::ClassSet& classes,
                      double alpha = 0.45);

}  // namespace ir_terrain::visualization
