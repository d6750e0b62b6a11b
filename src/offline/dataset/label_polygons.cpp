#include "ir_terrain/offline/dataset/label_polygons.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::offline::dataset {

std::vector<LabelMeShape> labelPolygons(const cv::Mat& labels,
                                        const std::map<int, std::string>& name_of_value,
                                        const LabelPolygonParams& params) {
  if (labels.empty() || labels.type() != CV_8UC1) {
    throw common::InvalidInput("labelPolygons: a CV_8UC1 label image is needed");
  }
  struct Region {
    double area;
    LabelMeShape shape;
  };
  std::vector<Region> regions;
  for (const auto& [value, name] : name_of_value) {
    const cv::Mat mask = labels == value;
    std::vector<std::vector<cv::Point>> contours;
    std::vector<cv::Vec4i> hierarchy;
    // Two levels: the outer outlines of the regions, then their holes. A region in a hole of
    // another of the same value is an outer outline again.
    cv::findContours(mask, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
    for (size_t i = 0; i < contours.size(); ++i) {
      if (hierarchy[i][3] >= 0) continue;  // a hole: what fills it is another region
      // The pixels inside the outline (its area through their centres, and half the outline):
      // a region in another's hole has fewer than that one.
      const double area = cv::contourArea(contours[i]) + contours[i].size() / 2.0 + 1;
      if (area < params.min_area_px) continue;
      std::vector<cv::Point> outline;
      cv::approxPolyDP(contours[i], outline, params.epsilon_px, true);
      if (outline.size() < 3) {  // a line of pixels: its box
        const cv::Rect box = cv::boundingRect(contours[i]);
        outline = {box.tl(),
                   {box.x + box.width - 1, box.y},
                   box.br() - cv::Point(1, 1),
                   {box.x, box.y + box.height - 1}};
      }
      LabelMeShape shape;
      shape.label = name;
      for (const cv::Point& p : outline) shape.points.emplace_back(p.x, p.y);
      regions.push_back({area, std::move(shape)});
    }
  }
  std::stable_sort(regions.begin(), regions.end(),
                   [](const Region& a, const Region& b) { return a.area > b.area; });
  std::vector<LabelMeShape> shapes;
  for (Region& r : regions) shapes.push_back(std::move(r.shape));
  return shapes;
}

}  // namespace ir_terrain::offline::dataset
