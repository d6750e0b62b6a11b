// Integral image (summed-area table) used by the Fast-Hessian detector and the U-SURF descriptor.
//
// Intensity convention: every input type is read as intensities normalised to [0, 1] of the
// type's full range, i.e. value / 255 for CV_8U and value / 65535 for CV_16U. The table itself
// stores the raw integer sums (exact, no rounding); unitScale() converts a raw box sum into
// normalised units. Consequences: a CV_16UC1 image equal to a CV_8UC1 image times 257 has exactly
// the same normalised box sums, so detector thresholds mean the same thing for both types. For
// thermal cameras whose 16-bit counts occupy a narrow band (e.g. 14 bits), the Hessian responses
// are correspondingly smaller; stretch the image or lower the threshold in that case.
//
// Storage: the table has (height + 1) x (width + 1) entries, row-major, stride() entries per row,
// entry (r, c) = sum of pixels with row < r and column < c (first row and column are zero).
//  - 8-bit inputs: uint32 entries with modulo-2^32 wrap-around. Differences of entries are exact
//    as long as the true box sum is < 2^32, which holds for any box of an 8-bit image of up to
//    2^24 pixels (larger 8-bit images switch to int64 storage).
//  - 16-bit inputs: int64 entries (exact for any realistic size).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::features {

class IntegralImage {
 public:
  enum class Storage { kUInt32, kInt64 };

  IntegralImage() = default;

  /// Builds the table from a CV_8UC1, CV_16UC1 or CV_8UC3 (BGR, converted to gray with
  /// cv::COLOR_BGR2GRAY) image; ROIs / non-continuous matrices are fine.
  /// Throws InvalidInput for an empty image or another type (the message names the type).
  /// Buffers are reused: no allocation when the image size and type class are unchanged.
  void compute(const cv::Mat& image);

  int width() const { return width_; }
  int height() const { return height_; }
  cv::Size size() const { return {width_, height_}; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  Storage storage() const { return storage_; }
  /// Entries per table row (= width() + 1).
  int stride() const { return stride_; }
  /// Multiply a raw box sum by this to get a sum of normalised intensities (1/255 or 1/65535).
  double unitScale() const { return unit_scale_; }

  /// Raw table; valid only for the matching storage(), nullptr otherwise.
  const uint32_t* data32() const { return storage_ == Storage::kUInt32 ? sum32_.data() : nullptr; }
  const int64_t* data64() const { return storage_ == Storage::kInt64 ? sum64_.data() : nullptr; }
  /// The table of the given element type (uint32_t or int64_t), null if stored the other way;
  /// for code templated on the sum type.
  template <typename Sum>
  const Sum* table() const;

  /// Sum of normalised intensities over the pixels [x, x + w) x [y, y + h), clipped to the image
  /// (pixels outside count as 0). Returns 0 for an empty intersection.
  double boxSum(int x, int y, int w, int h) const {
    int x0 = x < 0 ? 0 : x, y0 = y < 0 ? 0 : y;
    int x1 = x + w > width_ ? width_ : x + w, y1 = y + h > height_ ? height_ : y + h;
    if (x1 <= x0 || y1 <= y0) return 0.0;
    const size_t a = static_cast<size_t>(y0) * stride_, b = static_cast<size_t>(y1) * stride_;
    if (storage_ == Storage::kUInt32) {
      const uint32_t* s = sum32_.data();
      return static_cast<double>(s[b + x1] - s[a + x1] - s[b + x0] + s[a + x0]) * unit_scale_;
    }
    const int64_t* s = sum64_.data();
    return static_cast<double>(s[b + x1] - s[a + x1] - s[b + x0] + s[a + x0]) * unit_scale_;
  }

 private:
  int width_ = 0, height_ = 0, stride_ = 0;
  Storage storage_ = Storage::kUInt32;
  double unit_scale_ = 1.0 / 255.0;
  std::vector<uint32_t> sum32_;
  std::vector<int64_t> sum64_;
  cv::Mat gray_;  // conversion buffer for CV_8UC3 input
};

template <>
inline const uint32_t* IntegralImage::table<uint32_t>() const {
  return data32();
}
template <>
inline const int64_t* IntegralImage::table<int64_t>() const {
  return data64();
}

}  // namespace ir_terrain::features
