// Pictures for people: an IR frame beside its colour-coded label map, tiled into one sheet.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/visualization/label_overlay.h"

namespace ir_terrain::offline::visualization {

/// One tile per frame: the image and its label map side by side, captioned; `columns` tiles per
/// row, each tile scaled to `tile_width` pixels wide.
cv::Mat makeContactSheet(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& labels,
                         const std::vector<std::string>& captions, const common::ClassSet& classes,
                         int columns = 2, int tile_width = 640);

}  // namespace ir_terrain::offline::visualization
