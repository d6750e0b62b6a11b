#include "ir_terrain/visualization/contact_sheet.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/terrain_class.h"

namespace ir_terrain {

cv::Mat toDisplayBgr(const cv::Mat& image) {
  cv::Mat gray8;
  if (image.depth() == CV_16U) {
    // Robust stretch: thermal counts occupy a narrow band of the 16-bit range.
    cv::Mat sorted = image.reshape(1, 1).clone();
    cv::sort(sorted, sorted, cv::SORT_EVERY_ROW | cv::SORT_ASCENDING);
    const double lo = sorted.at<std::uint16_t>(0, sorted.cols / 100);
    const double hi = std::max(lo + 1.0, double(sorted.at<std::uint16_t>(0, sorted.cols * 99 / 100)));
    image.convertTo(gray8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  } else {
    gray8 = image;
  }
  cv::Mat bgr;
  if (gray8.channels() == 1) cv::cvtColor(gray8, bgr, cv::COLOR_GRAY2BGR);
  else bgr = gray8.clone();
  return bgr;
}

cv::Mat makeContactSheet(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& labels,
                         const std::vector<std::string>& captions, int columns, int tile_width) {
  CV_Assert(images.size() == labels.size() && !images.empty() && columns > 0);
  const double scale = 0.5 * tile_width / images[0].cols;
  const cv::Size half(tile_width / 2, static_cast<int>(images[0].rows * scale));
  const int caption_h = 22, pad = 6;
  const cv::Size tile(tile_width + pad, half.height + caption_h + pad);
  const int rows = static_cast<int>((images.size() + columns - 1) / columns);
  cv::Mat sheet(rows * tile.height + pad, columns * tile.width + pad, CV_8UC3, cv::Scalar(40, 40, 40));
  for (size_t i = 0; i < images.size(); ++i) {
    const int x = pad + static_cast<int>(i % columns) * tile.width;
    const int y = pad + static_cast<int>(i / columns) * tile.height;
    cv::Mat left, right;
    cv::resize(toDisplayBgr(images[i]), left, half, 0, 0, cv::INTER_AREA);
    cv::resize(colorizeLabels(labels[i]), right, half, 0, 0, cv::INTER_NEAREST);
    left.copyTo(sheet(cv::Rect(x, y + caption_h, half.width, half.height)));
    right.copyTo(sheet(cv::Rect(x + half.width, y + caption_h, half.width, half.height)));
    if (i < captions.size()) {
      cv::putText(sheet, captions[i], {x + 2, y + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
    }
  }
  return sheet;
}

}  // namespace ir_terrain
