// ir_terrain_scaling: the cost of the whole tracked frame as the work grows, against image size
// (320x256 to 1280x1024, the default drive rendered at each size, the same field of view) and
// against the feature count (640x512, grid cells from 32 to 7 px). Single thread; each figure
// is the median CPU time over a stretch of frames. Prints a Markdown table and draws a plot PNG.
//   ir_terrain_scaling [--out scaling.png] [--frames N]
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "drive_stretch.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"

namespace {

using namespace ir_terrain;

struct Point {
  double x, ms;
  std::string label;
};

using bench::DriveStretch;
using bench::threadCpuMs;

/// Median CPU ms per tracked frame over the stretch (the first two frames start the tracking and
/// are not counted), and the mean feature count.
std::pair<double, double> timePipeline(const DriveStretch& s, const learning::TerrainModel& base,
                                       int cell_size_px) {
  auto model = std::make_shared<learning::TerrainModel>(base);
  if (cell_size_px > 0) model->features.selection.cell_size_px = cell_size_px;
  pipeline::TerrainPipeline pipeline(model);
  pipeline::FrameResult result;
  std::vector<double> ms;
  double features = 0;
  for (size_t i = 0; i < s.images.size(); ++i) {
    const double start = threadCpuMs();
    pipeline.process(s.images[i], s.stamps[i], s.intrinsics, result);
    const double t = threadCpuMs() - start;
    if (i >= 2) {
      ms.push_back(t);
      features += static_cast<double>(result.keypoints.size());
    }
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return {ms[ms.size() / 2], features / static_cast<double>(ms.size())};
}

void drawPanel(cv::Mat& canvas, cv::Rect area, const std::vector<Point>& points,
               const std::string& x_title) {
  cv::rectangle(canvas, area, cv::Scalar(90, 90, 90));
  double x_max = 0, y_max = 0;
  for (const Point& p : points) {
    x_max = std::max(x_max, p.x);
    y_max = std::max(y_max, p.ms);
  }
  x_max *= 1.1;
  y_max *= 1.15;
  auto at = [&](double x, double y) {
    return cv::Point(area.x + static_cast<int>(x / x_max * area.width),
                     area.y + area.height - static_cast<int>(y / y_max * area.height));
  };
  // The line through the origin and the middle point: what linear growth would give.
  const Point& mid = points[points.size() / 2];
  cv::line(canvas, at(0, 0), at(x_max, mid.ms / mid.x * x_max), cv::Scalar(120, 120, 120), 1,
           cv::LINE_AA);
  for (size_t i = 0; i < points.size(); ++i) {
    if (i > 0)
      cv::line(canvas, at(points[i - 1].x, points[i - 1].ms), at(points[i].x, points[i].ms),
               cv::Scalar(0, 140, 255), 2, cv::LINE_AA);
    cv::circle(canvas, at(points[i].x, points[i].ms), 4, cv::Scalar(0, 140, 255), cv::FILLED,
               cv::LINE_AA);
    char text[64];
    std::snprintf(text, sizeof(text), "%s: %.1f ms", points[i].label.c_str(), points[i].ms);
    cv::putText(canvas, text, at(points[i].x, points[i].ms) + cv::Point(6, -6),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  cv::putText(canvas, x_title, cv::Point(area.x, area.y + area.height + 22),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  cv::putText(canvas, "grey: linear growth through the middle point",
              cv::Point(area.x, area.y + area.height + 42), cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(150, 150, 150), 1, cv::LINE_AA);
  cv::putText(canvas, "ms per tracked frame", cv::Point(area.x, area.y - 8),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "scaling.png";
  int frames = 20;
  for (int i = 1; i < argc; i += 2) {
    if (i + 1 == argc) {  // an option without its value, or --help
      std::fprintf(stderr, "usage: ir_terrain_scaling [--out scaling.png] [--frames N]\n");
      return 2;
    }
    if (!std::strcmp(argv[i], "--out"))
      out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--frames"))
      frames = std::max(5, std::atoi(argv[i + 1]));
    else {
      std::fprintf(stderr, "usage: ir_terrain_scaling [--out scaling.png] [--frames N]\n");
      return 2;
    }
  }
  cv::setNumThreads(1);
  const learning::TerrainModel model =
      learning::loadModel(std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/mlp-lm.yml");
  std::vector<Point> by_size, by_features;
  std::printf("| image | megapixels | features | ms per frame | ms per megapixel |\n");
  std::printf("| --- | --- | --- | --- | --- |\n");
  const std::vector<cv::Size> sizes = {{320, 256}, {640, 512}, {960, 768}, {1280, 1024}};
  for (const cv::Size& size : sizes) {
    const DriveStretch s = bench::renderDriveStretch(60, frames, size.width, size.height);
    const auto [ms, features] = timePipeline(s, model, 0);
    const double mp = size.area() / 1e6;
    std::printf("| %dx%d | %.3f | %.0f | %.2f | %.1f |\n", size.width, size.height, mp, features,
                ms, ms / mp);
    std::fflush(stdout);
    by_size.push_back({mp, ms, std::to_string(size.width) + "x" + std::to_string(size.height)});
  }
  std::printf("\n| cell size (640x512) | features | ms per frame | us per feature |\n");
  std::printf("| --- | --- | --- | --- |\n");
  const DriveStretch s640 = bench::renderDriveStretch(60, frames);
  for (int cell : {32, 24, 16, 12, 9, 7}) {
    const auto [ms, features] = timePipeline(s640, model, cell);
    std::printf("| %d px | %.0f | %.2f | %.1f |\n", cell, features, ms, ms * 1000 / features);
    std::fflush(stdout);
    by_features.push_back({features, ms, std::to_string(static_cast<int>(features))});
  }
  // Room on the right of each panel for the labels of its last point.
  cv::Mat canvas(540, 1220, CV_8UC3, cv::Scalar(40, 40, 40));
  drawPanel(canvas, cv::Rect(50, 40, 460, 420), by_size, "megapixels");
  drawPanel(canvas, cv::Rect(650, 40, 460, 420), by_features, "features per frame (640x512)");
  if (!cv::imwrite(out, canvas)) {
    std::fprintf(stderr, "ir_terrain_scaling: cannot write %s\n", out.c_str());
    return 1;
  }
  std::printf("\nplot: %s\n", out.c_str());
  return 0;
}
