// ir_terrain_bag_edit, the program that makes the rostests' faulty bags, run on a small bag:
// each edit does what README's "Test bags" says, and copies everything else.
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "ir_terrain/ros/image_conversion.h"
#include "test_bags.h"

namespace ir_terrain::ros_io {
namespace {

struct EditedBag {
  std::vector<cv::Mat> images;  // as the nodelet takes them (compressed ones decoded)
  std::vector<std::string> encodings;
  std::vector<double> stamps;
  std::vector<sensor_msgs::CameraInfo> infos;
  int tf = 0;
};

EditedBag edit(const std::string& name, const std::string& options) {
  const std::string in = test::writeBag("edit_in_" + name, {});
  const std::string out = testing::TempDir() + "/edit_out_" + name + ".bag";
  const std::string command =
      std::string(IR_TERRAIN_BAG_EDIT) + " --in " + in + " --out " + out + " " + options;
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  EditedBag e;
  rosbag::Bag bag(out, rosbag::bagmode::Read);
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    if (const auto raw = m.instantiate<sensor_msgs::Image>()) {
      e.images.push_back(monoImage(*raw).clone());
      e.encodings.push_back(raw->encoding);
      e.stamps.push_back(raw->header.stamp.toSec());
    } else if (const auto c = m.instantiate<sensor_msgs::CompressedImage>()) {
      EXPECT_EQ(m.getTopic(), "/ir/image_raw/compressed");
      e.images.push_back(decodeCompressedImage(*c));
      e.encodings.push_back(c->format);
      e.stamps.push_back(c->header.stamp.toSec());
    } else if (const auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
      e.infos.push_back(*info);
    } else {
      ++e.tf;
    }
  }
  return e;
}

double difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_INF);
}

TEST(BagEdit, CompressesLosslesslyAsPngAndCopiesTheRest) {
  const EditedBag e = edit("png", "--compress png");
  ASSERT_EQ(e.images.size(), static_cast<size_t>(test::kFrames));
  for (int i = 0; i < test::kFrames; ++i) {
    EXPECT_EQ(difference(e.images[i], test::frameImage(i, CV_8U)), 0.0) << "frame " << i;
    EXPECT_NEAR(e.stamps[i], test::kStart + i * test::kDt, 1e-9);
  }
  EXPECT_EQ(e.encodings[0], "mono8; png compressed");
  EXPECT_EQ(e.infos.size(), static_cast<size_t>(test::kFrames));
  EXPECT_EQ(e.tf, test::kFrames + 1) << "/tf and /tf_static copied";
}

TEST(BagEdit, FreezesFramesOnThePreviousOneWithTheirOwnStamps) {
  const EditedBag e = edit("freeze", "--freeze 5:3");
  ASSERT_EQ(e.images.size(), static_cast<size_t>(test::kFrames));
  for (int i = 5; i < 8; ++i) {
    EXPECT_EQ(difference(e.images[i], test::frameImage(4, CV_8U)), 0.0) << "frame " << i;
    EXPECT_NEAR(e.stamps[i], test::kStart + i * test::kDt, 1e-9);
  }
  EXPECT_EQ(difference(e.images[8], test::frameImage(8, CV_8U)), 0.0);
}

TEST(BagEdit, DropsFramesButNotTheirCameraInfo) {
  const EditedBag e = edit("drop", "--drop 0.5 --seed 3");
  EXPECT_GT(e.images.size(), 5u);
  EXPECT_LT(e.images.size(), 25u);
  EXPECT_EQ(e.infos.size(), static_cast<size_t>(test::kFrames));
}

TEST(BagEdit, RepeatsTheBagWithStampsThatKeepIncreasing) {
  const EditedBag e = edit("repeat", "--repeat 3");
  ASSERT_EQ(e.images.size(), static_cast<size_t>(3 * test::kFrames));
  for (size_t i = 1; i < e.stamps.size(); ++i) EXPECT_GT(e.stamps[i], e.stamps[i - 1]) << i;
  EXPECT_EQ(difference(e.images[test::kFrames], test::frameImage(0, CV_8U)), 0.0);
}

TEST(BagEdit, WritesGreyAsBgr8AndGrowsCameraInfoForTelemetryRows) {
  const EditedBag bgr = edit("bgr8", "--encoding bgr8");
  ASSERT_FALSE(bgr.images.empty());
  EXPECT_EQ(bgr.encodings[0], "bgr8");
  EXPECT_EQ(difference(bgr.images[3], test::frameImage(3, CV_8U)), 0.0) << "grey stays grey";

  const EditedBag rows = edit("telemetry", "--telemetry-rows 2");
  ASSERT_FALSE(rows.images.empty());
  EXPECT_EQ(rows.images[0].rows, 50);
  EXPECT_EQ(difference(rows.images[0].rowRange(2, 50), test::frameImage(0, CV_8U)), 0.0);
  ASSERT_FALSE(rows.infos.empty());
  EXPECT_EQ(rows.infos[0].height, 50u);
  EXPECT_DOUBLE_EQ(rows.infos[0].K[5], test::intrinsics().cy + 2);
}

TEST(BagEdit, RefusesBadOptions) {
  const std::string in = test::writeBag("edit_bad", {});
  for (const char* options : {"--drop 1", "--compress gif"}) {
    const std::string command = std::string(IR_TERRAIN_BAG_EDIT) + " --in " + in + " --out " +
                                testing::TempDir() + "/edit_bad_out.bag " + options +
                                " 2>/dev/null";
    EXPECT_NE(std::system(command.c_str()), 0) << options;
  }
}

}  // namespace
}  // namespace ir_terrain::ros_io
