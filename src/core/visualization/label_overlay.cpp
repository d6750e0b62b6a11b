#include "ir_terrain/visualization/label_overlay.h"

#include <algorithm>
#include <cstdint>

#include <opencv2/imgproc.hpp>

namespace ir_terrain::visualization {

cv::Mat toDisplayBgr(const cv::Mat& image) {
  cv::Mat gray8;
  if (image.depth() == CV_16U) {
    // Robust stretch: thermal counts occupy a narrow band of the 16-bit range.
    cv::Mat sorted = image.reshape(1, 1).clone();
    cv::sort(sorted, sorted, cv::SORT_EVERY_ROW | cv::SORT_ASCENDING);
    const double lo = sorted.at<std::uint16_t>(0, sorted.cols / 100);
    const double hi =
        std::max(lo + 1.0, double(sorted.at<std::uint16_t>(0, sorted.cols * 99 / 100)));
    image.convertTo(gray8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  } else {
    gray8 = image;
  }
  cv::Mat bgr;
  if (gray8.channels() == 1)
    cv::cvtColor(gray8, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = gray8.clone();
  return bgr;
}

namespace {

// Colour of every byte value: one look-up per pixel.
cv::Mat colorTable(const common::ClassSet& classes) {
  cv::Mat table(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) table.at<cv::Vec3b>(0, v) = classes.color(v);
  return table;
}

}  // namespace

cv::Mat colorizeLabels(const cv::Mat& labels, const common::ClassSet& classes) {
  CV_Assert(labels.type() == CV_8UC1);
  if (labels.empty()) return cv::Mat(labels.size(), CV_8UC3);
  cv::Mat color;
  cv::Mat labels3;
  cv::cvtColor(labels, labels3, cv::COLOR_GRAY2BGR);
  cv::LUT(labels3, colorTable(classes), color);
  return color;
}

cv::Mat overlayLabels(const cv::Mat& image, const cv::Mat& labels, const common::ClassSet& classes,
                      double alpha) {
  cv::Mat out = toDisplayBgr(image);
  CV_Assert(labels.type() == CV_8UC1 && labels.size() == out.size());
  const cv::Mat table = colorTable(classes);
  for (int r = 0; r < out.rows; ++r) {
    cv::Vec3b* px = out.ptr<cv::Vec3b>(r);
    const std::uint8_t* l = labels.ptr<std::uint8_t>(r);
    for (int c = 0; c < out.cols; ++c) {
      if (l[c] == 0) continue;
      const cv::Vec3b colour = table.at<cv::Vec3b>(0, l[c]);
      for (int k = 0; k < 3; ++k) {
        px[c][k] = cv::saturate_cast<std::uint8_t>((1 - alpha) * px[c][k] + alpha * colour[k]);
      }
    }
  }
  return out;
}

}  // namespace ir_terrain::visualization
