#include "ir_terrain/ros/image_conversion.h"

#include <sensor_msgs/image_encodings.h>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

bool isSupportedEncoding(const std::string& encoding) {
  return encoding == enc::MONO8 || encoding == enc::MONO16 || encoding == enc::TYPE_16UC1;
}

cv::Mat imageView(const sensor_msgs::Image& msg) {
  if (!isSupportedEncoding(msg.encoding)) {
    throw InvalidInput("unsupported image encoding '" + msg.encoding +
                       "': the terrain nodelet takes mono8, mono16 and 16UC1");
  }
  if (msg.width == 0 || msg.height == 0) {
    throw InvalidInput("empty image (" + std::to_string(msg.width) + "x" +
                       std::to_string(msg.height) + ")");
  }
  const int bytes_per_pixel = msg.encoding == enc::MONO8 ? 1 : 2;
  if (msg.step < msg.width * bytes_per_pixel) {
    throw InvalidInput("image step " + std::to_string(msg.step) + " is smaller than width " +
                       std::to_string(msg.width) + " x " + std::to_string(bytes_per_pixel) +
                       " bytes");
  }
  if (msg.data.size() != static_cast<size_t>(msg.step) * msg.height) {
    throw InvalidInput("image data holds " + std::to_string(msg.data.size()) +
                       " bytes, but step x height is " +
                       std::to_string(static_cast<size_t>(msg.step) * msg.height));
  }
  if (bytes_per_pixel == 2 && msg.is_bigendian) {
    throw InvalidInput("big-endian 16-bit images are not supported");
  }
  if (bytes_per_pixel == 2 && msg.step % 2 != 0) {
    throw InvalidInput("16-bit image step " + std::to_string(msg.step) + " is odd");
  }
  return cv::Mat(static_cast<int>(msg.height), static_cast<int>(msg.width),
                 bytes_per_pixel == 1 ? CV_8UC1 : CV_16UC1,
                 const_cast<std::uint8_t*>(msg.data.data()), msg.step);
}

}  // namespace ir_terrain::ros_io
