#include "ir_terrain/ros/image_conversion.h"

#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

namespace {

// What each encoding the nodelet takes holds: OpenCV's type of a pixel row, and how the
// luminance of a colour one is made (-1: none, it is single-channel already).
struct EncodingLayout {
  const char* name;
  int type;
  int to_gray;
};
const EncodingLayout kLayouts[] = {
    {"mono8", CV_8UC1, -1},
    {"8UC1", CV_8UC1, -1},
    {"mono16", CV_16UC1, -1},
    {"16UC1", CV_16UC1, -1},
    {"bgr8", CV_8UC3, cv::COLOR_BGR2GRAY},
    {"rgb8", CV_8UC3, cv::COLOR_RGB2GRAY},
    {"bgra8", CV_8UC4, cv::COLOR_BGRA2GRAY},
    {"rgba8", CV_8UC4, cv::COLOR_RGBA2GRAY},
    {"yuv422", CV_8UC2, cv::COLOR_YUV2GRAY_UYVY},
};

const EncodingLayout* layoutOf(const std::string& encoding) {
  for (const EncodingLayout& l : kLayouts) {
    if (encoding == l.name) return &l;
  }
  return nullptr;
}

const EncodingLayout& checkedLayout(const std::string& encoding) {
  const EncodingLayout* layout = layoutOf(encoding);
  if (!layout) {
    throw common::InvalidInput("unsupported image encoding '" + encoding +
                               "': the terrain nodelet takes mono8, 8UC1, mono16, 16UC1, and "
                               "bgr8, rgb8, bgra8, rgba8 and yuv422 by their luminance");
  }
  return *layout;
}

std::string trimmed(const std::string& s) {
  const size_t first = s.find_first_not_of(' ');
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(' ') - first + 1);
}

// Whether a colour image's channels differ somewhere: a false-colour palette rather than grey
// in colour clothes. A grid of some 2,000 pixels decides, so that it costs next to nothing;
// differences of a grey level or two (chroma rounding, JPEG) do not count.
bool coloured(const cv::Mat& image, int encoding_type) {
  constexpr int kTolerance = 2;
  const int step_r = std::max(1, image.rows / 40), step_c = std::max(1, image.cols / 50);
  for (int r = 0; r < image.rows; r += step_r) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(r);
    for (int c = 0; c < image.cols; c += step_c) {
      const std::uint8_t* p = row + static_cast<size_t>(c) * image.channels();
      if (encoding_type == CV_8UC2) {
        // UYVY: the even pixel's byte 0 is U, the odd pixel's is V; grey is 128.
        if (std::abs(p[0] - 128) > kTolerance) return true;
      } else if (std::abs(p[0] - p[1]) > kTolerance || std::abs(p[1] - p[2]) > kTolerance) {
        return true;
      }
    }
  }
  return false;
}

// imageView() for an encoding already looked up.
cv::Mat viewOf(const sensor_msgs::Image& msg, const EncodingLayout& layout) {
  if (msg.width == 0 || msg.height == 0) {
    throw common::InvalidInput("empty image (" + std::to_string(msg.width) + "x" +
                               std::to_string(msg.height) + ")");
  }
  const size_t bytes_per_pixel = CV_ELEM_SIZE(layout.type);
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
  const bool sixteen = CV_MAT_DEPTH(layout.type) == CV_16U;
  if (sixteen && msg.is_bigendian) {
    throw common::InvalidInput("big-endian 16-bit images are not supported");
  }
  if (sixteen && msg.step % 2 != 0) {
    throw common::InvalidInput("16-bit image step " + std::to_string(msg.step) + " is odd");
  }
  if (layout.type == CV_8UC2 && msg.width % 2 != 0) {
    throw common::InvalidInput("yuv422 image of odd width " + std::to_string(msg.width) +
                               ": its pixels come in pairs");
  }
  return cv::Mat(static_cast<int>(msg.height), static_cast<int>(msg.width), layout.type,
                 const_cast<std::uint8_t*>(msg.data.data()), msg.step);
}

}  // namespace

bool isSupportedEncoding(const std::string& encoding) {
  return layoutOf(encoding) != nullptr;
}

cv::Mat imageView(const sensor_msgs::Image& msg) {
  return viewOf(msg, checkedLayout(msg.encoding));
}

cv::Mat monoImage(const sensor_msgs::Image& msg, bool* false_colour) {
  const EncodingLayout& layout = checkedLayout(msg.encoding);
  const cv::Mat view = viewOf(msg, layout);
  if (false_colour) *false_colour = false;
  if (layout.to_gray < 0) return view;
  if (false_colour) *false_colour = coloured(view, layout.type);
  cv::Mat gray;
  cv::cvtColor(view, gray, layout.to_gray);
  return gray;
}

cv::Mat decodeCompressedImage(const sensor_msgs::CompressedImage& msg, bool* false_colour) {
  // "mono16; png compressed" carries the encoding before the ';'; "png" alone does not.
  const size_t semicolon = msg.format.find(';');
  const std::string encoding =
      semicolon == std::string::npos ? "" : trimmed(msg.format.substr(0, semicolon));
  if (!encoding.empty()) checkedLayout(encoding);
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
  // OpenCV decodes colour as BGR(A), whatever the encoding was before compression.
  const bool colour = decoded.type() == CV_8UC3 || decoded.type() == CV_8UC4;
  if (decoded.type() != CV_8UC1 && decoded.type() != CV_16UC1 && !colour) {
    throw common::InvalidInput(
        "the compressed image (format '" + msg.format + "') decodes to " +
        std::to_string(decoded.channels()) + " channel(s) of " +
        (decoded.depth() == CV_8U    ? "8"
         : decoded.depth() == CV_16U ? "16"
                                     : "other") +
        "-bit data: the terrain nodelet takes single-channel 8- or 16-bit images, or 8-bit "
        "colour by its luminance");
  }
  const bool sixteen = decoded.type() == CV_16UC1;
  if (!encoding.empty() && sixteen != (encoding == enc::MONO16 || encoding == enc::TYPE_16UC1)) {
    throw common::InvalidInput("the compressed image says '" + encoding + "' but decodes to " +
                               (sixteen ? "16" : "8") + "-bit data");
  }
  if (false_colour) *false_colour = colour && coloured(decoded, decoded.type());
  if (!colour) return decoded;
  cv::Mat gray;
  cv::cvtColor(decoded, gray, decoded.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

sensor_msgs::CompressedImage encodeCompressedImage(const sensor_msgs::Image& msg,
                                                   const std::string& codec, int jpeg_quality) {
  const cv::Mat image = imageView(msg);
  if (image.channels() != 1 && msg.encoding != enc::BGR8) {
    throw common::InvalidInput(
        "the compressed plugin's form is made here for mono and bgr8 "
        "images, not " +
        msg.encoding);
  }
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
