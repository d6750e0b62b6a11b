// Pictures for people: an IR frame beside its colour-coded label map, tiled into one sheet.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain {

/// Converts any supported frame (8-bit, or 16-bit stretched between its 1st and 99th percentile)
/// to an 8-bit BGR image for display.
cv::Mat toDisplayBgr(const cv::Mat& image);

/// One tile per frame: the image and its label map side by side, captioned; `columns` tiles per
/// row, each tile scaled to `tile_width` pixels wide.
cv::Mat makeContactSheet(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& labels,
                         const std::vector<std::string>& captions, int columns = 2,
                         int tile_width = 640);

}  // namespace ir_terrain
