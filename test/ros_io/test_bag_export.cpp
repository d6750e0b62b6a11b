// `ir_terrain export` (ros/bag_export.h) on bags written here with rosbag: raw, 16-bit PNG and
// JPEG recordings; frames by --every and by motion; camera.yaml and poses.txt read back through
// the Dataset reader every tool uses; the errors that name the topic, the frame or the problem.
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <Eigen/Geometry>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/ros/bag_export.h"
#include "ir_terrain/ros/camera_info_conversion.h"
#include "test_bags.h"

namespace ir_terrain::ros_io {
namespace {

namespace fs = std::filesystem;
using test::BagSpec;
using test::frameImage;
using test::kDt;
using test::kFrames;
using test::kStart;
using test::worldTCamera;
using test::writeBag;

BagExportOptions optionsFor(const std::string& bag, const std::string& name) {
  BagExportOptions o;
  o.bag = bag;
  o.out = testing::TempDir() + "/export_" + name;
  fs::remove_all(o.out);
  return o;
}

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const common::Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BagExport, WritesEveryRawFrameAsRecordedWithCameraYamlSplitAndEmptyLabels) {
  const BagExportOptions o = optionsFor(writeBag("raw8", {}), "raw8");
  const BagExportResult r = exportBag(o);
  EXPECT_EQ(r.image_topic, "/ir/image_raw");
  EXPECT_EQ(r.image_type, "sensor_msgs/Image");
  EXPECT_EQ(r.encoding, "mono8");
  EXPECT_EQ(r.messages, kFrames);
  ASSERT_EQ(r.frames, kFrames);
  EXPECT_TRUE(r.camera_yaml) << r.camera_info_problem;

  const offline::dataset::Dataset d = offline::dataset::Dataset::open(o.out);
  ASSERT_EQ(d.frames().size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    const cv::Mat image = d.image(offline::dataset::frameName(i));
    ASSERT_EQ(image.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(image, frameImage(i, CV_8U), cv::NORM_INF), 0.0) << "frame " << i;
  }
  ASSERT_TRUE(d.intrinsics().has_value());
  EXPECT_EQ(d.intrinsics()->width, 64);
  EXPECT_DOUBLE_EQ(d.intrinsics()->fx, 60);
  EXPECT_FALSE(d.pose(offline::dataset::frameName(0)).has_value()) << "no --pose-frame";
  EXPECT_FALSE(fs::exists(fs::path(o.out) / "poses.txt"));
  EXPECT_TRUE(fs::is_directory(fs::path(o.out) / "labels"));
  EXPECT_TRUE(fs::is_empty(fs::path(o.out) / "labels"));
  // The default split: a tenth of the frames for test (3), the rest but their guard bands.
  EXPECT_EQ(d.split("test").size(), 3u);
  EXPECT_EQ(d.split("train").size(), static_cast<size_t>(kFrames - 3 * 3));
  EXPECT_EQ(r.split.train.size(), d.split("train").size());
}

TEST(BagExport, PosesComeFromTfThroughStaticAndMovingTransforms) {
  BagExportOptions o = optionsFor(writeBag("raw8_tf", {}), "poses");
  o.pose_frame = "ir_optical_gt";
  const BagExportResult r = exportBag(o);
  EXPECT_EQ(r.world_frame, "world");
  EXPECT_EQ(r.without_pose, 0) << r.first_pose_problem;
  EXPECT_FALSE(r.poses_static);
  const offline::dataset::Dataset d = offline::dataset::Dataset::open(o.out);
  for (int i = 0; i < kFrames; ++i) {
    const auto pose = d.pose(offline::dataset::frameName(i));
    ASSERT_TRUE(pose.has_value()) << "frame " << i;
    EXPECT_NEAR(pose->stamp, kStart + i * kDt, 1e-6);
    EXPECT_LT((pose->world_T_camera.matrix() - worldTCamera(i).matrix()).norm(), 1e-6)
        << "frame " << i;
  }
}

TEST(BagExport, SaysWhenOnlyStaticTransformsGiveThePose) {
  BagExportOptions o = optionsFor(writeBag("raw8_static", {}), "static");
  o.pose_frame = "ir_optical_gt";
  o.world_frame = "base_gt";  // the mounting alone
  const BagExportResult r = exportBag(o);
  EXPECT_EQ(r.frames, kFrames);
  EXPECT_TRUE(r.poses_static);
  // One posed frame says nothing of motion.
  BagExportOptions one = optionsFor(o.bag, "static_one");
  one.pose_frame = "ir_optical_gt";
  one.duration_s = 0.05;
  const BagExportResult single = exportBag(one);
  EXPECT_EQ(single.frames, 1);
  EXPECT_FALSE(single.poses_static);
}

TEST(BagExport, PicksFramesByEveryAndByMotionWithinTheTimeWindow) {
  const std::string bag = writeBag("raw8_pick", {});
  BagExportOptions every = optionsFor(bag, "every");
  every.every = 3;
  EXPECT_EQ(exportBag(every).frames, 10);
  const offline::dataset::Dataset d = offline::dataset::Dataset::open(every.out);
  EXPECT_EQ(cv::norm(d.image("000001"), frameImage(3, CV_8U), cv::NORM_INF), 0.0);

  // 0.1 m per frame: 0.35 m takes every fourth frame.
  BagExportOptions moved = optionsFor(bag, "motion");
  moved.pose_frame = "ir_optical_gt";
  moved.min_motion_m = 0.35;
  EXPECT_EQ(exportBag(moved).frames, 8);  // frames 0, 4, ..., 28
  const offline::dataset::Dataset dm = offline::dataset::Dataset::open(moved.out);
  EXPECT_NEAR(dm.pose("000002")->stamp, kStart + 8 * kDt, 1e-6);
  // 1 deg per frame: 2.5 deg takes every third.
  BagExportOptions turned = optionsFor(bag, "turn");
  turned.pose_frame = "ir_optical_gt";
  turned.min_motion_deg = 2.5;
  EXPECT_EQ(exportBag(turned).frames, 10);

  // 1.0 s from 0.45 s after the start: frames 5 to 14.
  BagExportOptions window = optionsFor(bag, "window");
  window.start_s = 0.45;
  window.duration_s = 1.0;
  const BagExportResult r = exportBag(window);
  EXPECT_EQ(r.messages, 10);
  EXPECT_EQ(cv::norm(offline::dataset::Dataset::open(window.out).image("000000"),
                     frameImage(5, CV_8U), cv::NORM_INF),
            0.0);
}

TEST(BagExport, SixteenBitPngAndJpegRecordingsAreStoredAsDecoded) {
  BagSpec png16;
  png16.codec = "png";
  png16.depth = CV_16U;
  BagExportOptions o = optionsFor(writeBag("png16", png16), "png16");
  o.image_topic = "/ir/image_raw";  // finds /ir/image_raw/compressed
  const BagExportResult r = exportBag(o);
  EXPECT_EQ(r.image_topic, "/ir/image_raw/compressed");
  EXPECT_EQ(r.image_type, "sensor_msgs/CompressedImage");
  EXPECT_EQ(r.depth, CV_16U);
  EXPECT_TRUE(r.camera_yaml) << "camera_info beside /ir/image_raw/compressed";
  const offline::dataset::Dataset d = offline::dataset::Dataset::open(o.out);
  const cv::Mat first = d.image("000000");
  ASSERT_EQ(first.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(first, frameImage(0, CV_16U), cv::NORM_INF), 0.0) << "PNG is lossless";

  BagSpec jpeg;
  jpeg.codec = "jpeg";
  const BagExportOptions j = optionsFor(writeBag("jpeg", jpeg), "jpeg");
  EXPECT_EQ(exportBag(j).frames, kFrames);
  const cv::Mat decoded = offline::dataset::Dataset::open(j.out).image("000007");
  ASSERT_EQ(decoded.type(), CV_8UC1);
  EXPECT_LT(cv::norm(decoded, frameImage(7, CV_8U), cv::NORM_L1) / decoded.total(), 12.0)
      << "JPEG at quality 90";
}

TEST(BagExport, RefusesMissingAndAmbiguousTopicsListingTheBagsImageTopics) {
  BagExportOptions missing = optionsFor(writeBag("topics", {}), "missing");
  missing.image_topic = "/thermal/image";
  const std::string e = errorOf([&] { exportBag(missing); });
  EXPECT_NE(e.find("no image topic '/thermal/image'"), std::string::npos) << e;
  EXPECT_NE(e.find("/ir/image_raw (sensor_msgs/Image, 30 messages)"), std::string::npos) << e;

  BagSpec two;
  two.second_topic = "/ir/image_mono";
  const BagExportOptions ambiguous = optionsFor(writeBag("two_topics", two), "ambiguous");
  const std::string a = errorOf([&] { exportBag(ambiguous); });
  EXPECT_NE(a.find("several image topics"), std::string::npos) << a;
  EXPECT_NE(a.find("/ir/image_mono"), std::string::npos) << a;
  EXPECT_NE(a.find("/ir/image_raw"), std::string::npos) << a;
  EXPECT_FALSE(fs::exists(ambiguous.out)) << "nothing written";
}

TEST(BagExport, RefusesAFrameOfAnotherSizeNamingIt) {
  BagSpec odd;
  odd.odd_size_frame = 12;
  const BagExportOptions o = optionsFor(writeBag("mixed", odd), "mixed");
  const std::string e = errorOf([&] { exportBag(o); });
  EXPECT_NE(e.find("message 13 (stamp 101.2"), std::string::npos) << e;
  EXPECT_NE(e.find("32x24 mono8, the frames before it 64x48 mono8"), std::string::npos) << e;
}

TEST(BagExport, RefusesBadOptionsByName) {
  auto refusal = [](const std::function<void(BagExportOptions&)>& change) {
    BagExportOptions o;
    o.bag = "drive.bag";
    o.out = "out";
    change(o);
    return errorOf([&] { o.validate(); });
  };
  EXPECT_NE(refusal([](BagExportOptions& o) { o.every = 0; }).find("every = 0"), std::string::npos);
  EXPECT_NE(refusal([](BagExportOptions& o) { o.min_motion_deg = 200; }).find("min_motion_deg"),
            std::string::npos);
  EXPECT_NE(refusal([](BagExportOptions& o) { o.min_motion_m = 0.5; }).find("needs the camera's"),
            std::string::npos);
  EXPECT_NE(refusal([](BagExportOptions& o) { o.out.clear(); }).find("output folder"),
            std::string::npos);
  EXPECT_EQ(refusal([](BagExportOptions& o) {
              o.pose_frame = "ir_optical";
              o.min_motion_m = 1;
            }),
            "(no error)");
}

TEST(BagExport, WithoutCameraInfoThereIsNoCameraYamlAndTheResultSaysWhy) {
  BagSpec bare;
  bare.camera_info = false;
  bare.tf = false;
  BagExportOptions o = optionsFor(writeBag("no_info", bare), "no_info");
  const BagExportResult r = exportBag(o);
  EXPECT_EQ(r.frames, kFrames);
  EXPECT_FALSE(r.camera_yaml);
  EXPECT_EQ(r.camera_info_problem, "no sensor_msgs/CameraInfo on /ir/camera_info");
  EXPECT_FALSE(fs::exists(fs::path(o.out) / "camera.yaml"));
  EXPECT_FALSE(offline::dataset::Dataset::open(o.out).intrinsics().has_value());

  // No tf: a pose frame is refused by name; so is motion selection without one.
  BagExportOptions posed = optionsFor(o.bag, "no_tf");
  posed.pose_frame = "ir_optical_gt";
  EXPECT_NE(errorOf([&] { exportBag(posed); }).find("no tf frame 'ir_optical_gt'"),
            std::string::npos);
  BagExportOptions moving = optionsFor(o.bag, "no_pose_motion");
  moving.min_motion_m = 0.5;
  EXPECT_NE(errorOf([&] { exportBag(moving); }).find("needs the camera's poses"),
            std::string::npos);
  // An output folder that holds frames already is not written into.
  BagExportOptions again = o;
  EXPECT_NE(errorOf([&] { exportBag(again); }).find("is not empty"), std::string::npos);
}

TEST(BagExport, AFailedExportLeavesNothingBehind) {
  // A split that does not fit the frames is known at the end, a frame of another size midway.
  BagExportOptions split = optionsFor(writeBag("raw8_split", {}), "failed_split");
  split.test = 50;
  EXPECT_NE(errorOf([&] { exportBag(split); }).find("does not fit in 30 frames"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(split.out));
  EXPECT_FALSE(fs::exists(split.out + ".partial"));
  BagSpec odd;
  odd.odd_size_frame = 12;
  const BagExportOptions mixed = optionsFor(writeBag("mixed_again", odd), "failed_mixed");
  errorOf([&] { exportBag(mixed); });
  EXPECT_FALSE(fs::exists(mixed.out));
  // An empty folder is taken, and filled; named with a slash at its end too.
  BagExportOptions empty = optionsFor(writeBag("raw8_empty", {}), "into_empty");
  fs::create_directories(empty.out);
  empty.out += "/";
  EXPECT_EQ(exportBag(empty).frames, kFrames);
  EXPECT_TRUE(fs::exists(fs::path(empty.out) / "images" / "000029.png"));
}

}  // namespace
}  // namespace ir_terrain::ros_io
