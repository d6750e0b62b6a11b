// Turns fuzzer bytes into an image, for the fuzz targets that need one.
//
// Bytes that start with the signature of an image file (PNG, JPEG, TIFF, BMP, PNM, ...) are
// decoded by OpenCV as a camera driver or a dataset would decode them, so any depth and channel
// count comes out. Other bytes are read as a raw image, which lets the fuzzer reach every size,
// type and pixel value without having to get a file format right:
//
//   byte 0     element type: depth (bits 0-2: CV_8U, CV_8S, ... CV_64F, CV_16F) and
//              channels - 1 (bits 3-4)
//   bytes 1-2  width, bytes 3-4 height (little-endian, taken modulo max_side, at least 1)
//   the rest   pixel bytes, repeated to fill the image (zeros when there are none)
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace ir_terrain::fuzz {

inline bool looksLikeImageFile(const std::uint8_t* data, size_t size) {
  static const std::vector<std::vector<std::uint8_t>> signatures = {{0x89, 'P', 'N', 'G'},
                                                                    {0xff, 0xd8, 0xff},
                                                                    {'I', 'I', '*', 0},
                                                                    {'M', 'M', 0, '*'},
                                                                    {'B', 'M'},
                                                                    {'P', '2'},
                                                                    {'P', '5'},
                                                                    {'P', '6'},
                                                                    {'R', 'I', 'F', 'F'},
                                                                    {'#', '?'},
                                                                    {0x76, 0x2f, 0x31, 0x01}};
  for (const auto& s : signatures) {
    if (size >= s.size() && std::memcmp(data, s.data(), s.size()) == 0) return true;
  }
  return false;
}

/// The image the bytes describe; empty when an image file does not decode. Raw images are at
/// most max_side pixels wide and high.
inline cv::Mat imageFromBytes(const std::uint8_t* data, size_t size, int max_side) {
  if (looksLikeImageFile(data, size)) {
    const cv::Mat bytes(1, static_cast<int>(size), CV_8UC1, const_cast<std::uint8_t*>(data));
    return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  }
  if (size < 5) return cv::Mat();
  const int depth = data[0] & 7;
  const int channels = 1 + ((data[0] >> 3) & 3);
  const int width = 1 + (data[1] | data[2] << 8) % max_side;
  const int height = 1 + (data[3] | data[4] << 8) % max_side;
  cv::Mat image(height, width, CV_MAKETYPE(depth, channels));
  const size_t bytes = image.total() * image.elemSize();
  std::uint8_t* dst = image.ptr();
  const std::uint8_t* pixels = data + 5;
  const size_t n = size - 5;
  if (n == 0) {
    std::memset(dst, 0, bytes);
  } else {
    for (size_t done = 0; done < bytes; done += std::min(n, bytes - done)) {
      std::memcpy(dst + done, pixels, std::min(n, bytes - done));
    }
  }
  return image;
}

}  // namespace ir_terrain::fuzz
