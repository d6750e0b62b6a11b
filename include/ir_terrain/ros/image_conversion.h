// Conversions between ROS image messages and the core library's images.
#pragma once

#include <string>

#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <opencv2/core.hpp>

namespace ir_terrain::ros_io {

/// Encodings the terrain nodelet takes: mono8, 8UC1, mono16 and 16UC1.
bool isSupportedEncoding(const std::string& encoding);

/// A view (no copy) of a mono8 / 8UC1 / mono16 / 16UC1 image as CV_8UC1 or CV_16UC1. Throws
/// InvalidInput naming the problem: an unsupported encoding (named), an empty image, a step
/// too small for the width, a data size that disagrees with step x height, or big-endian data.
cv::Mat imageView(const sensor_msgs::Image& msg);

/// Decodes a sensor_msgs/CompressedImage (PNG, 8- or 16-bit, or JPEG) with OpenCV into CV_8UC1
/// or CV_16UC1. `format` is image_transport's "<encoding>; <codec> compressed[ <encoding>]"
/// (e.g. "mono16; png compressed") or a bare codec ("png", "jpeg"): an encoding given there must
/// be one the nodelet takes and agree with the decoded image. Throws InvalidInput naming the
/// problem: an unsupported encoding (named), no data, data OpenCV cannot decode, or a decoded
/// image that is not single-channel 8/16-bit or disagrees with the encoding.
cv::Mat decodeCompressedImage(const sensor_msgs::CompressedImage& msg);

/// The CompressedImage image_transport's compressed plugin would publish for a mono8, mono16 or
/// 16UC1 image: `codec` "png" (lossless, 8 or 16 bit) or "jpeg" (8 bit only, `jpeg_quality`).
/// Throws InvalidInput for an image imageView() refuses, or 16-bit data with jpeg.
sensor_msgs::CompressedImage encodeCompressedImage(const sensor_msgs::Image& msg,
                                                   const std::string& codec, int jpeg_quality = 90);

}  // namespace ir_terrain::ros_io
