#include "ir_terrain/ros/image_conversion.h"

#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

namespace {

void checkEncoding(const std::string& encoding) {
  if (!isSupportedEncoding(encoding)) {
    throw common::InvalidInput("unsupported image encoding '" + encoding +
                               "': the terrain nodelet takes mono8, 8UC1, mono16 and 16UC1");
  }
}

std::string trimmed(const std::string& s) {
  const size_t first = s.find_first_not_of(' ');
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(' ') - first + 1);
}

}  // namespace

bool isSupportedEncoding(const std::string& encoding) {
  return encoding == enc::MONO8 || encoding == enc::TYPE_8UC1 || encoding == enc::MONO16 ||
         encoding == enc::TYPE_16UC1;
}

cv::Mat imageView(const sensor_msgs::Image& msg) {
  checkEncoding(msg.encoding);
  if (msg.width == 0 || msg.height == 0) {
    throw common::InvalidInput("empty image (" + std::to_string(msg.width) + "x" +
                               std::to_string(msg.height) + ")");
  }
  const int bytes_per_pixel = msg.encoding == enc::MONO8 || msg.encoding == enc::TYPE_8UC1 ? 1 : 2;
  if (msg.step < msg.width * bytes_per_pixel) {
    throw common::InvalidInput("image step " + std::to_string(msg.step) +
                               " is smaller than width " + std::to_string(msg.width) + " x " +
                               std::to_string(bytes_per_pixel) + " bytes");
  }
  if (msg.data.size() != static_cast<size_t>(msg.step) * msg.height) {
    throw common::InvalidInput("image data holds " + std::to_string(msg.data.size()) +
                               " bytes, but step x height is " +
                               std::to_string(static_cast<size_t>(msg.step) * msg.height));
  }
  if (bytes_per_pixel == 2 && msg.is_bigendian) {
    throw common::InvalidInput("big-endian 16-bit images are not supported");
  }
  if (bytes_per_pixel == 2 && msg.step % 2 != 0) {
    throw common::InvalidInput("16-bit image step " + std::to_string(msg.step) + " is odd");
  }
  return cv::Mat(static_cast<int>(msg.height), static_cast<int>(msg.width),
                 bytes_per_pixel == 1 ? CV_8UC1 : CV_16UC1,
                 const_cast<std::uint8_t*>(msg.data.data()), msg.step);
}

cv::Mat decodeCompressedImage(const sensor_msgs::CompressedImage& msg) {
  // "mono16; png compressed" carries the encoding before the ';'; "png" alone does not.
  const size_t semicolon = msg.format.find(';');
  const std::string encoding =
      semicolon == std::string::npos ? "" : trimmed(msg.format.substr(0, semicolon));
  if (!encoding.empty()) checkEncoding(encoding);
  if (msg.data.empty())
    throw common::InvalidInput("empty compressed image (format '" + msg.format + "')");
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(msg.data, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    decoded.release();  // reported below, as data that cannot be decoded
  }
  if (decoded.empty()) {
    throw common::InvalidInput("cannot decode the compressed image (format '" + msg.format + "', " +
                               std::to_string(msg.data.size()) + " bytes)");
  }
  if (decoded.type() != CV_8UC1 && decoded.type() != CV_16UC1) {
    throw common::InvalidInput(
        "the compressed image (format '" + msg.format + "') decodes to " +
        std::to_string(decoded.channels()) + " channel(s) of " +
        (decoded.depth() == CV_8U    ? "8"
         : decoded.depth() == CV_16U ? "16"
                                     : "other") +
        "-bit data: the terrain nodelet takes single-channel 8- or 16-bit images");
  }
  const bool sixteen = decoded.type() == CV_16UC1;
  if (!encoding.empty() && sixteen != (encoding == enc::MONO16 || encoding == enc::TYPE_16UC1)) {
    throw common::InvalidInput("the compressed image says '" + encoding + "' but decodes to " +
                               (sixteen ? "16" : "8") + "-bit data");
  }
  return decoded;
}

sensor_msgs::CompressedImage encodeCompressedImage(const sensor_msgs::Image& msg,
                                                   const std::string& codec, int jpeg_quality) {
  const cv::Mat image = imageView(msg);
  if (codec != "png" && codec != "jpeg") {
    throw common::InvalidInput("unknown codec '" + codec + "': png or jpeg");
  }
  if (codec == "jpeg" && image.depth() != CV_8U) {
    throw common::InvalidInput("jpeg holds 8-bit images only, not " + msg.encoding);
  }
  sensor_msgs::CompressedImage out;
  out.header = msg.header;
  out.format = msg.encoding + "; " + codec + " compressed";
  const std::vector<int> options = codec == "jpeg"
                                       ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality}
                                       : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
  if (!cv::imencode("." + codec, image, out.data, options)) {
    throw common::InvalidInput("OpenCV could not encode the image as " + codec);
  }
  return out;
}

}  // namespace ir_terrain::ros_io
