// A grey image as a camera sends it in yuv422 (UYVY): U and V neutral (128), Y the grey level.
// For the tests of colour input (ir_terrain_ros_tests, bad_input.test).
#pragma once

#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <cstdint>

#include <opencv2/core.hpp>

namespace ir_terrain::test {

inline sensor_msgs::Image greyAsUyvy(const cv::Mat& grey) {
  sensor_msgs::Image uyvy;
  uyvy.encoding = sensor_msgs::image_encodings::YUV422;
  uyvy.width = grey.cols;
  uyvy.height = grey.rows;
  uyvy.step = 2 * uyvy.width;
  uyvy.data.resize(static_cast<size_t>(uyvy.step) * uyvy.height);
  for (int r = 0; r < grey.rows; ++r) {
    for (int c = 0; c < grey.cols; ++c) {
      std::uint8_t* p = &uyvy.data[static_cast<size_t>(r) * uyvy.step + 2 * c];
      p[0] = 128;
      p[1] = grey.at<std::uint8_t>(r, c);
    }
  }
  return uyvy;
}

}  // namespace ir_terrain::test
