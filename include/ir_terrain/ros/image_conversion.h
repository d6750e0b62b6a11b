// Conversions between ROS image messages and the core library's images.
#pragma once

#include <string>

#include <sensor_msgs/Image.h>
#include <opencv2/core.hpp>

namespace ir_terrain::ros_io {

/// Encodings the terrain nodelet takes: mono8, mono16 and 16UC1.
bool isSupportedEncoding(const std::string& encoding);

/// A view (no copy) of a mono8 / mono16 / 16UC1 image as CV_8UC1 or CV_16UC1. Throws
/// InvalidInput naming the problem: an unsupported encoding (named), an empty image, a step
/// too small for the width, a data size that disagrees with step x height, or big-endian data.
cv::Mat imageView(const sensor_msgs::Image& msg);

}  // namespace ir_terrain::ros_io
