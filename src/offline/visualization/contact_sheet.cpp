#include "ir_terrain/offline/visualization/contact_sheet.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/terrain_class.h"

namespace ir_terrain::offline::visualization {

cv::Mat makeContactSheet(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& labels,
                         const std::vector<std::string>& captions, const common::ClassSet& classes,
                         int columns, int tile_width) {
  CV_Assert(images.size() == labels.size() && !images.empty() && columns > 0);
  const double scale = 0.5 * tile_width / images[0].cols;
  const cv::Size half(tile_width / 2, static_cast<int>(images[0].rows * scale));
  const int caption_h = 22, pad = 6;
  const cv::Size tile(tile_width + pad, half.height + caption_h + pad);
  const int rows = static_cast<int>((images.size() + columns - 1) / columns);
  cv::Mat sheet(rows * tile.height + pad, columns * tile.width + pad, CV_8UC3,
                cv::Scalar(40, 40, 40));
  for (size_t i = 0; i < images.size(); ++i) {
    const int x = pad + static_cast<int>(i % columns) * tile.width;
    const int y = pad + static_cast<int>(i / columns) * tile.height;
    cv::Mat left, right;
    cv::resize(ir_terrain::visualization::toDisplayBgr(images[i]), left, half, 0, 0,
               cv::INTER_AREA);
    cv::resize(ir_terrain::visualization::colorizeLabels(labels[i], classes), right, half, 0, 0,
               cv::INTER_NEAREST);
    left.copyTo(sheet(cv::Rect(x, y + caption_h, half.width, half.height)));
    right.copyTo(sheet(cv::Rect(x + half.width, y + caption_h, half.width, half.height)));
    if (i < captions.size()) {
      cv::putText(sheet, captions[i], {x + 2, y + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    }
  }
  return sheet;
}

}  // namespace ir_terrain::offline::visualization
