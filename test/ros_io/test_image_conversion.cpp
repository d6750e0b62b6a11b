// The ROS layer's image conversions, without a master: colour frames by their luminance (grey in
// colour clothes stays the same grey), the false-colour flag, yuv422, compressed colour.
#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>

#include <string>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grey_uyvy.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/ros/image_conversion.h"

namespace ir_terrain::ros_io {
namespace {

namespace enc = sensor_msgs::image_encodings;

// A grey scene with structure at every grey level.
cv::Mat greyScene() {
  cv::Mat grey(48, 64, CV_8UC1);
  for (int r = 0; r < grey.rows; ++r) {
    for (int c = 0; c < grey.cols; ++c) grey.at<std::uint8_t>(r, c) = (r * 5 + c * 3) & 0xff;
  }
  return grey;
}

sensor_msgs::Image message(const std::string& encoding, const cv::Mat& image) {
  return *cv_bridge::CvImage(std_msgs::Header(), encoding, image).toImageMsg();
}

TEST(ImageConversion, GreyInColourChannelsGivesTheSameGrey) {
  const cv::Mat grey = greyScene();
  cv::Mat bgr, bgra;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);
  for (const auto& [encoding, image] : {std::pair{enc::BGR8, bgr}, std::pair{enc::RGB8, bgr},
                                        std::pair{enc::BGRA8, bgra}, std::pair{enc::RGBA8, bgra}}) {
    SCOPED_TRACE(encoding);
    bool false_colour = true;
    const cv::Mat mono = monoImage(message(encoding, image), &false_colour);
    ASSERT_EQ(mono.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(mono, grey, cv::NORM_INF), 0.0);
    EXPECT_FALSE(false_colour);
  }
}

TEST(ImageConversion, ColourIsTakenByItsLuminanceAndFalseColourIsFlagged) {
  cv::Mat palette;
  cv::applyColorMap(greyScene(), palette, cv::COLORMAP_JET);
  cv::Mat expected, rgb;
  cv::cvtColor(palette, expected, cv::COLOR_BGR2GRAY);
  cv::cvtColor(palette, rgb, cv::COLOR_BGR2RGB);
  bool false_colour = false;
  EXPECT_EQ(cv::norm(monoImage(message(enc::BGR8, palette), &false_colour), expected, cv::NORM_INF),
            0.0);
  EXPECT_TRUE(false_colour);
  false_colour = false;
  // rgb8 is read in its own channel order: the same luminance.
  EXPECT_LE(cv::norm(monoImage(message(enc::RGB8, rgb), &false_colour), expected, cv::NORM_INF),
            1.0);
  EXPECT_TRUE(false_colour);
}

TEST(ImageConversion, Yuv422IsTakenByItsLumaAndChromaFlagsColour) {
  const cv::Mat grey = greyScene();
  sensor_msgs::Image uyvy = test::greyAsUyvy(grey);
  bool false_colour = true;
  EXPECT_EQ(cv::norm(monoImage(uyvy, &false_colour), grey, cv::NORM_INF), 0.0);
  EXPECT_FALSE(false_colour);
  uyvy.data[0] = 200;  // one pixel's U away from grey
  monoImage(uyvy, &false_colour);
  EXPECT_TRUE(false_colour);
}

TEST(ImageConversion, MonoIsAViewAndOtherEncodingsAreNamed) {
  const cv::Mat grey = greyScene();
  const sensor_msgs::Image msg = message(enc::MONO8, grey);
  const cv::Mat view = monoImage(msg);
  EXPECT_EQ(view.data, msg.data.data()) << "a mono frame is not copied";
  sensor_msgs::Image bayer = msg;
  bayer.encoding = enc::BAYER_RGGB8;
  try {
    monoImage(bayer);
    FAIL() << "bayer_rggb8 was taken";
  } catch (const common::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("'bayer_rggb8'"), std::string::npos) << e.what();
  }
}

TEST(ImageConversion, CompressedColourIsDecodedToItsLuminance) {
  const cv::Mat grey = greyScene();
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  sensor_msgs::CompressedImage msg;
  msg.format = "bgr8; png compressed";
  ASSERT_TRUE(cv::imencode(".png", bgr, msg.data));
  bool false_colour = true;
  const cv::Mat decoded = decodeCompressedImage(msg, &false_colour);
  ASSERT_EQ(decoded.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(decoded, grey, cv::NORM_INF), 0.0);
  EXPECT_FALSE(false_colour);
}

}  // namespace
}  // namespace ir_terrain::ros_io
