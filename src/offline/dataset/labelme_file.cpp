#include "ir_terrain/offline/dataset/labelme_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::offline::dataset {
namespace {

using nlohmann::json;

// Pillow, which labelme draws with, takes the whole pixels of its float coordinates (a C cast:
// towards zero); measured against labelme's own output (test_labelme.cpp).
cv::Point pixel(const cv::Point2d& p) {
  return {static_cast<int>(p.x), static_cast<int>(p.y)};
}

// Pillow's filled polygon on whole-pixel vertices: on each row, the spans between the edges'
// crossings (sorted, in pairs), each from the pixel nearest its left end to the pixel nearest its
// right end; an edge's last row counts its crossing twice unless it is the polygon's last row,
// so that a vertex between two edges keeps the pairs; horizontal edges are filled as they are.
void fillPolygon(cv::Mat& labels, const std::vector<cv::Point>& v, std::uint8_t value) {
  auto span = [&](int y, double x0, double x1) {
    if (y < 0 || y >= labels.rows) return;
    const int from = std::max(0, static_cast<int>(std::floor(x0 + 0.5)));
    const int to = std::min(labels.cols - 1, static_cast<int>(std::ceil(x1 - 0.5)));
    for (int x = from; x <= to; ++x) labels.at<std::uint8_t>(y, x) = value;
  };
  int top = v[0].y, bottom = v[0].y;
  for (const cv::Point& p : v) {
    top = std::min(top, p.y);
    bottom = std::max(bottom, p.y);
  }
  const size_t n = v.size();
  std::vector<double> crossings;
  for (int y = std::max(top, 0); y <= std::min(bottom, labels.rows - 1); ++y) {
    crossings.clear();
    for (size_t i = 0; i < n; ++i) {
      const cv::Point a = v[i], b = v[(i + 1) % n];
      if (a.y == b.y) continue;
      const cv::Point lo = a.y < b.y ? a : b, hi = a.y < b.y ? b : a;
      if (y < lo.y || y > hi.y) continue;
      const double x = lo.x + static_cast<double>(y - lo.y) * (hi.x - lo.x) / (hi.y - lo.y);
      crossings.push_back(x);
      if (y == hi.y && y < bottom) crossings.push_back(x);
    }
    std::sort(crossings.begin(), crossings.end());
    for (size_t i = 1; i < crossings.size(); i += 2) span(y, crossings[i - 1], crossings[i]);
  }
  for (size_t i = 0; i < n; ++i) {
    const cv::Point a = v[i], b = v[(i + 1) % n];
    if (a.y == b.y) span(a.y, std::min(a.x, b.x), std::max(a.x, b.x));
  }
}

// Pillow's filled ellipse in the box of whole pixels [x0, x1] x [y0, y1]: the pixels whose
// centres are inside the ellipse that touches the box's outer edges.
void fillEllipseInBox(cv::Mat& labels, int x0, int y0, int x1, int y1, std::uint8_t value) {
  const double cx = (x0 + x1) / 2.0, cy = (y0 + y1) / 2.0;
  const double a = (x1 - x0 + 1) / 2.0, b = (y1 - y0 + 1) / 2.0;
  for (int y = std::max(y0, 0); y <= std::min(y1, labels.rows - 1); ++y) {
    const double dy = (y - cy) / b;
    for (int x = std::max(x0, 0); x <= std::min(x1, labels.cols - 1); ++x) {
      const double dx = (x - cx) / a;
      if (dx * dx + dy * dy <= 1.0) labels.at<std::uint8_t>(y, x) = value;
    }
  }
}

size_t pointsFor(const std::string& type) {
  if (type == "rectangle" || type == "circle" || type == "line") return 2;
  if (type == "point") return 1;
  return 0;  // polygon (at least 3), linestrip (at least 2)
}

}  // namespace

LabelMeFile readLabelMeFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw common::FileFormatError(path + ": cannot be read");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw common::FileFormatError(path + ": not a LabelMe JSON file (" + e.what() + ")");
  }
  auto fail = [&](const std::string& what) { throw common::FileFormatError(path + ": " + what); };
  if (!doc.is_object()) fail("not a LabelMe JSON file (no object at the top)");
  LabelMeFile file;
  try {
    if (!doc.contains("shapes") || !doc["shapes"].is_array()) fail("no \"shapes\" list");
    if (!doc.contains("imageWidth") || !doc.contains("imageHeight")) {
      fail("no \"imageWidth\" and \"imageHeight\"");
    }
    file.image_width = doc["imageWidth"].get<int>();
    file.image_height = doc["imageHeight"].get<int>();
    if (file.image_width < 1 || file.image_height < 1 || file.image_width > 100000 ||
        file.image_height > 100000) {
      fail("image size " + std::to_string(file.image_width) + "x" +
           std::to_string(file.image_height));
    }
    if (doc.contains("imagePath") && doc["imagePath"].is_string()) {
      file.image_path = doc["imagePath"].get<std::string>();
    }
    int index = 0;
    for (const json& s : doc["shapes"]) {
      const std::string where = "shape " + std::to_string(index++);
      LabelMeShape shape;
      if (!s.contains("label") || !s["label"].is_string()) fail(where + " has no label");
      shape.label = s["label"].get<std::string>();
      if (s.contains("shape_type") && !s["shape_type"].is_null()) {
        shape.shape_type = s["shape_type"].get<std::string>();
      }
      const std::string& type = shape.shape_type;
      if (type != "polygon" && type != "rectangle" && type != "circle" && type != "line" &&
          type != "linestrip" && type != "point") {
        fail(where + " ('" + shape.label + "'): unknown shape_type '" + type + "'");
      }
      if (!s.contains("points") || !s["points"].is_array()) fail(where + " has no points");
      for (const json& p : s["points"]) {
        if (!p.is_array() || p.size() != 2) fail(where + ": a point is not [x, y]");
        const cv::Point2d point(p[0].get<double>(), p[1].get<double>());
        // Beyond a few image sizes a point is not one drawn on this image (and would not fit
        // the pixel arithmetic).
        const double reach = 4.0 * std::max(file.image_width, file.image_height);
        if (!(std::abs(point.x) <= reach && std::abs(point.y) <= reach)) {
          fail(where + " ('" + shape.label + "'): point (" + std::to_string(point.x) + ", " +
               std::to_string(point.y) + ") is far outside the " +
               std::to_string(file.image_width) + "x" + std::to_string(file.image_height) +
               " image");
        }
        shape.points.push_back(point);
      }
      const size_t expected = pointsFor(type);
      const size_t least = type == "polygon" ? 3 : type == "linestrip" ? 2 : expected;
      if ((expected && shape.points.size() != expected) || shape.points.size() < least) {
        fail(where + " ('" + shape.label + "', " + type + ") has " +
             std::to_string(shape.points.size()) + " points");
      }
      file.shapes.push_back(std::move(shape));
    }
  } catch (const json::exception& e) {
    fail(std::string("a value of the wrong type (") + e.what() + ")");
  }
  return file;
}

void writeLabelMeFile(const std::string& path, const LabelMeFile& file) {
  json shapes = json::array();
  for (const LabelMeShape& s : file.shapes) {
    json points = json::array();
    for (const cv::Point2d& p : s.points) points.push_back({p.x, p.y});
    shapes.push_back({{"label", s.label},
                      {"points", points},
                      {"group_id", nullptr},
                      {"shape_type", s.shape_type},
                      {"flags", json::object()}});
  }
  const json doc = {{"version", "5.1.1"},
                    {"flags", json::object()},
                    {"shapes", shapes},
                    {"imagePath", file.image_path},
                    {"imageData", nullptr},
                    {"imageHeight", file.image_height},
                    {"imageWidth", file.image_width}};
  std::ofstream out(path);
  out << doc.dump(2) << "\n";
  if (!out) throw common::FileFormatError(path + ": cannot be written");
}

RasterisedLabels rasteriseLabelMe(const LabelMeFile& file,
                                  const std::map<std::string, int>& value_of_label,
                                  const std::string& path) {
  RasterisedLabels out;
  out.labels = cv::Mat::zeros(file.image_height, file.image_width, CV_8UC1);
  for (const LabelMeShape& s : file.shapes) {
    const auto it = value_of_label.find(s.label);
    if (it == value_of_label.end()) {
      std::string known;
      for (const auto& [name, value] : value_of_label) known += (known.empty() ? "" : ", ") + name;
      throw common::InvalidInput(path + ": unknown label '" + s.label + "' (known: " + known +
                                 "; --map NAME=CLASS gives it a class)");
    }
    const cv::Scalar value(it->second);
    if (s.shape_type == "polygon") {
      std::vector<cv::Point> polygon;
      for (const cv::Point2d& p : s.points) polygon.push_back(pixel(p));
      fillPolygon(out.labels, polygon, static_cast<std::uint8_t>(it->second));
    } else if (s.shape_type == "rectangle") {
      const cv::Point a = pixel(s.points[0]), b = pixel(s.points[1]);
      cv::rectangle(out.labels, a, b, value, cv::FILLED, cv::LINE_8);
    } else if (s.shape_type == "circle") {
      // labelme: the ellipse in the box of the centre +- the distance to the second point.
      const cv::Point2d c = s.points[0];
      const double r = cv::norm(s.points[1] - c);
      const cv::Point lo = pixel({c.x - r, c.y - r}), hi = pixel({c.x + r, c.y + r});
      fillEllipseInBox(out.labels, lo.x, lo.y, hi.x, hi.y, static_cast<std::uint8_t>(it->second));
    } else {
      ++out.ignored;  // line, linestrip, point: no area
    }
  }
  return out;
}

}  // namespace ir_terrain::offline::dataset
