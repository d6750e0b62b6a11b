// LabelMe's annotation files (labelme 5, Debian's `labelme`: polygons drawn over an image, one
// JSON file per image) and their label image, rasterised the way labelme's own
// `labelme.utils.shapes_to_label` does: shapes in file order, each painting over those before it;
// polygons, rectangles and circles filled with their outline. Lines, line strips and points mark
// no area: they are left out and counted.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::offline::dataset {

struct LabelMeShape {
  std::string label;
  std::string shape_type = "polygon";  ///< polygon, rectangle, circle, line, linestrip, point
  std::vector<cv::Point2d> points;     ///< pixels, x right, y down (pixel centres at integers)
};

struct LabelMeFile {
  std::string image_path;  ///< as written, relative to the JSON file
  int image_width = 0, image_height = 0;
  std::vector<LabelMeShape> shapes;
};

/// Reads a LabelMe JSON file. Throws FileFormatError naming the file and what is wrong: not JSON,
/// no shapes or image size, a shape without label, with points of the wrong number for its type
/// or far outside the image, an unknown shape type. (imagePath may be absent.)
LabelMeFile readLabelMeFile(const std::string& path);

/// Writes one, as labelme saves it (version, flags, shapes with group_id and flags, imagePath,
/// imageData null: labelme loads the image from imagePath).
void writeLabelMeFile(const std::string& path, const LabelMeFile& file);

struct RasterisedLabels {
  cv::Mat labels;   ///< CV_8UC1 of the file's image size, 0 where no shape is
  int ignored = 0;  ///< lines, line strips and points
};

/// The label image of a file: each shape painted with the value its label maps to in
/// `value_of_label`. Throws InvalidInput naming `path` and the label for a label not in it.
RasterisedLabels rasteriseLabelMe(const LabelMeFile& file,
                                  const std::map<std::string, int>& value_of_label,
                                  const std::string& path);

}  // namespace ir_terrain::offline::dataset
