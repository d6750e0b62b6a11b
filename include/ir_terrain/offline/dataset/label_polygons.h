// A label image as LabelMe shapes that paint it back (rasteriseLabelMe, in order): what
// `ir_terrain labels prelabel` writes, so that a person corrects a model's segmentation in
// labelme instead of drawing every frame from nothing.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/offline/dataset/labelme_file.h"

namespace ir_terrain::offline::dataset {

struct LabelPolygonParams {
  double epsilon_px = 1.5;  ///< the largest distance of a simplified outline from the region's
  double min_area_px = 24;  ///< smaller regions are left to the region around them
};

/// One polygon per connected region of each label value named in `name_of_value` (0, unknown,
/// among them: where the model was not sure), its outline simplified (cv::approxPolyDP), larger
/// regions first: a region inside another (in a hole of it) comes after it and paints over it.
std::vector<LabelMeShape> labelPolygons(const cv::Mat& labels,
                                        const std::map<int, std::string>& name_of_value,
                                        const LabelPolygonParams& params = {});

}  // namespace ir_terrain::offline::dataset
