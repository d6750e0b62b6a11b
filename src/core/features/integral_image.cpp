#include "ir_terrain/features/integral_image.h"

#include <string>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::features {

namespace {

template <typename Pixel, typename Sum>
void accumulate(const cv::Mat& image, Sum* table, int stride) {
  const int w = image.cols, h = image.rows;
  for (int c = 0; c < stride; ++c) table[c] = 0;
  for (int r = 0; r < h; ++r) {
    const Pixel* src = image.ptr<Pixel>(r);
    const Sum* above = table + static_cast<size_t>(r) * stride;
    Sum* row = table + static_cast<size_t>(r + 1) * stride;
    Sum running = 0;
    row[0] = 0;
    for (int c = 0; c < w; ++c) {
      running += static_cast<Sum>(src[c]);
      row[c + 1] = above[c + 1] + running;  // uint32: modulo 2^32 by design
    }
  }
}

}  // namespace

void IntegralImage::compute(const cv::Mat& image) {
  if (image.empty()) throw common::InvalidInput("IntegralImage::compute: empty image");
  const cv::Mat* src = &image;
  switch (image.type()) {
    case CV_8UC1:
    case CV_16UC1:
      break;
    case CV_8UC3:
      cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
      src = &gray_;
      break;
    default:
      throw common::InvalidInput("IntegralImage::compute: unsupported image type " +
                                 cv::typeToString(image.type()) +
                                 " (expected CV_8UC1, CV_16UC1 or CV_8UC3)");
  }
  width_ = src->cols;
  height_ = src->rows;
  stride_ = width_ + 1;
  const size_t entries = static_cast<size_t>(height_ + 1) * stride_;
  const bool eight_bit = src->depth() == CV_8U;
  const bool fits32 = eight_bit && static_cast<uint64_t>(width_) * height_ <= (1ull << 24);
  unit_scale_ = eight_bit ? 1.0 / 255.0 : 1.0 / 65535.0;
  if (fits32) {
    storage_ = Storage::kUInt32;
    sum32_.resize(entries);
    accumulate<uint8_t, uint32_t>(*src, sum32_.data(), stride_);
  } else {
    storage_ = Storage::kInt64;
    sum64_.resize(entries);
    if (eight_bit)
      accumulate<uint8_t, int64_t>(*src, sum64_.data(), stride_);
    else
      accumulate<uint16_t, int64_t>(*src, sum64_.data(), stride_);
  }
}

}  // namespace ir_terrain::features
