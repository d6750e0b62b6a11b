#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/dataset/dataset.h"

namespace fs = std::filesystem;

namespace ir_terrain {
namespace {

std::string freshDir(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("ir_terrain_" + name);
  fs::remove_all(dir);
  return dir.string();
}

StampedPose poseOf(int i) {
  StampedPose p;
  p.stamp = 100.0 + i / 30.0;
  p.world_T_camera.linear() =
      Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  p.world_T_camera.translation() = Eigen::Vector3d(i * 0.5, -1.25 * i, 1.6);
  return p;
}

std::string writeSmallDataset(const std::string& name) {
  const std::string dir = freshDir(name);
  const auto k = CameraIntrinsics::fromFieldOfView(32, 24, 50.0);
  DatasetWriter writer(dir, k);
  for (int i = 0; i < 5; ++i) {
    cv::Mat image(24, 32, CV_8UC1, cv::Scalar(10 * i)), labels(24, 32, CV_8UC1, cv::Scalar(i % 4));
    writer.addFrame(i, image, labels, poseOf(i));
  }
  writer.writePoses();
  writer.writeSplit("train", {0, 2, 4});
  writer.writeSplit("test", {1});
  return dir;
}

TEST(Dataset, RoundTrip) {
  const Dataset d = Dataset::open(writeSmallDataset("roundtrip"));
  ASSERT_EQ(d.frames().size(), 5u);
  EXPECT_EQ(d.frames()[3], "000003");
  EXPECT_EQ(d.split("train"), (std::vector<std::string>{"000000", "000002", "000004"}));
  EXPECT_EQ(d.split("test"), (std::vector<std::string>{"000001"}));
  EXPECT_EQ(d.image("000002").at<std::uint8_t>(3, 3), 20);
  EXPECT_EQ(d.labels("000003").at<std::uint8_t>(3, 3), 3);
  ASSERT_TRUE(d.intrinsics().has_value());
  EXPECT_EQ(d.intrinsics()->width, 32);
  EXPECT_NEAR(d.intrinsics()->fx, CameraIntrinsics::fromFieldOfView(32, 24, 50.0).fx, 1e-9);
  for (int i = 0; i < 5; ++i) {
    const auto pose = d.pose(frameName(i));
    ASSERT_TRUE(pose.has_value());
    EXPECT_NEAR(pose->stamp, poseOf(i).stamp, 1e-6);
    EXPECT_LT((pose->world_T_camera.matrix() - poseOf(i).world_T_camera.matrix()).norm(), 1e-5);
  }
}

TEST(Dataset, BadLabelsAreRefusedWithTheFileName) {
  const std::string dir = writeSmallDataset("badlabels");
  const Dataset d = Dataset::open(dir);
  cv::imwrite(dir + "/labels/000001.png", cv::Mat(10, 10, CV_8UC1, cv::Scalar(1)));
  cv::imwrite(dir + "/labels/000002.png", cv::Mat(24, 32, CV_8UC1, cv::Scalar(7)));
  fs::remove(dir + "/labels/000003.png");
  auto message = [&](const std::string& name) {
    try {
      d.labels(name);
    } catch (const FileFormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("000001").find("10x10 but the image is 32x24"), std::string::npos)
      << message("000001");
  EXPECT_NE(message("000002").find("unknown label value 7"), std::string::npos);
  EXPECT_NE(message("000003").find("000003.png: label image is missing"), std::string::npos);
}

TEST(Dataset, MalformedFilesAreRefused) {
  const std::string dir = writeSmallDataset("malformed");
  {
    std::ofstream(dir + "/train.txt") << "000000\n000099\n";
  }
  EXPECT_THROW(Dataset::open(dir).split("train"), FileFormatError);
  {
    std::ofstream(dir + "/poses.txt") << "1.0 2.0 3.0\n";
  }
  EXPECT_THROW(Dataset::open(dir), FileFormatError);
  fs::remove(dir + "/poses.txt");
  {
    std::ofstream(dir + "/camera.yaml") << "image_width: 32\nimage_height: 24\n";
  }
  try {
    Dataset::open(dir);
    FAIL() << "camera.yaml without camera_matrix accepted";
  } catch (const FileFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Dataset::open(freshDir("nothing_here")), FileFormatError);
}

TEST(DriveSplit, SpreadAlongTheDriveWithGuardBands) {
  const DriveSplit s = makeDriveSplit(240, 70, 10, 4);
  ASSERT_EQ(s.train.size(), 70u);
  ASSERT_EQ(s.test.size(), 10u);
  const std::set<int> train(s.train.begin(), s.train.end());
  EXPECT_EQ(train.size(), 70u);
  for (int t : s.test) {
    for (int g = t - 4; g <= t + 4; ++g) EXPECT_FALSE(train.count(g)) << "train frame " << g;
  }
  // Spread: the first and last test frames sit near the ends of the drive.
  EXPECT_LT(s.test.front(), 24);
  EXPECT_GT(s.test.back(), 216);
  EXPECT_LT(s.train.front(), 10);
  EXPECT_GT(s.train.back(), 225);
  EXPECT_THROW(makeDriveSplit(10, 8, 5, 0), InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain
