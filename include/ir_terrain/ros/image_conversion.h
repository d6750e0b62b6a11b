// Conversions between ROS image messages and the core library's images.
#pragma once

#include <string>

#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <opencv2/core.hpp>

namespace ir_terrain::ros_io {

/// Encodings the terrain nodelet takes: mono8, 8UC1, mono16 and 16UC1, and the colour ones
/// thermal drivers publish (bgr8, rgb8, bgra8, rgba8, yuv422 = UYVY), taken by their luminance.
bool isSupportedEncoding(const std::string& encoding);

/// A view (no copy) of the message's pixels as they are: CV_8UC1 or CV_16UC1 for the mono
/// encodings, CV_8UC3/CV_8UC4 for colour, CV_8UC2 for yuv422. Throws InvalidInput naming the
/// problem: an unsupported encoding (named), an empty image, a step too small for the width, a
/// data size that disagrees with step x height, big-endian 16-bit data, an odd yuv422 width.
cv::Mat imageView(const sensor_msgs::Image& msg);

/// The single-channel image the pipeline takes: the view of a mono image, or the luminance
/// (CV_8UC1, ITU-R BT.601 weights, so grey stays the same grey) of a colour one. With
/// `false_colour`: set when a colour image's channels differ, i.e. a false-colour palette, whose
/// luminance does not follow the scene's temperatures. Throws as imageView().
cv::Mat monoImage(const sensor_msgs::Image& msg, bool* false_colour = nullptr);

/// Decodes a sensor_msgs/CompressedImage (PNG, 8- or 16-bit, or JPEG) with OpenCV into CV_8UC1
/// or CV_16UC1; colour is taken by its luminance, `false_colour` as for monoImage(). `format` is
/// image_transport's "<encoding>; <codec> compressed[ <encoding>]" (e.g. "mono16; png compressed")
/// or a bare codec ("png", "jpeg"): an encoding given there must be one the nodelet takes and agree
/// with the decoded image. Throws InvalidInput naming the problem: an unsupported encoding (named),
/// no data, data OpenCV cannot decode, or a decoded image that is neither single-channel 8/16-bit
/// nor 8-bit colour, or disagrees with the encoding.
cv::Mat decodeCompressedImage(const sensor_msgs::CompressedImage& msg,
                              bool* false_colour = nullptr);

/// The CompressedImage image_transport's compressed plugin would publish for a mono8, mono16,
/// 16UC1 or bgr8 image: `codec` "png" (lossless, 8 or 16 bit) or "jpeg" (8 bit only,
/// `jpeg_quality`). Throws InvalidInput for an image imageView() refuses, or 16-bit data with jpeg.
sensor_msgs::CompressedImage encodeCompressedImage(const sensor_msgs::Image& msg,
                                                   const std::string& codec, int jpeg_quality = 90);

}  // namespace ir_terrain::ros_io
