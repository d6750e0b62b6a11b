#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"

namespace fs = std::filesystem;

namespace ir_terrain::offline::dataset {
namespace {

std::string freshDir(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("ir_terrain_" + name);
  fs::remove_all(dir);
  return dir.string();
}

common::StampedPose poseOf(int i) {
  common::StampedPose p;
  p.stamp = 100.0 + i / 30.0;
  p.world_T_camera.linear() =
      Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  p.world_T_camera.translation() = Eigen::Vector3d(i * 0.5, -1.25 * i, 1.6);
  return p;
}

std::string writeSmallDataset(const std::string& name) {
  const std::string dir = freshDir(name);
  const auto k = common::CameraIntrinsics::fromFieldOfView(32, 24, 50.0);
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
  EXPECT_NEAR(d.intrinsics()->fx, common::CameraIntrinsics::fromFieldOfView(32, 24, 50.0).fx, 1e-9);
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
    } catch (const common::FileFormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("000001").find("10x10 but the image is 32x24"), std::string::npos)
      << message("000001");
  EXPECT_NE(message("000002").find("unknown label value 7"), std::string::npos);
  EXPECT_NE(message("000003").find("000003.png: label image is missing"), std::string::npos);
}

// classes.yaml gives a dataset classes of its own; without it, values above 3 are refused with
// a message that says where other classes come from.
TEST(Dataset, ClassesYamlGivesItsOwnClasses) {
  std::vector<common::TerrainClassInfo> four = common::ClassSet::method().classes();
  four.push_back({"water", common::paletteColor(4), true});
  const common::ClassSet classes(four);
  const std::string dir = freshDir("own_classes");
  DatasetWriter writer(dir, std::nullopt, classes);
  for (int i = 0; i < 2; ++i) {
    writer.addFrame(i, cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)), cv::Mat(8, 8, CV_8UC1, cv::Scalar(4)),
                    poseOf(i));
  }
  ASSERT_TRUE(fs::exists(dir + "/classes.yaml"));
  const Dataset d = Dataset::open(dir);
  EXPECT_EQ(d.classes(), classes);
  EXPECT_EQ(d.labels("000001").at<std::uint8_t>(2, 2), 4);
  cv::imwrite(dir + "/labels/000001.png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(5)));
  try {
    d.labels("000001");
    ADD_FAILURE() << "label value 5 of four classes was accepted";
  } catch (const common::FileFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown label value 5 (expected 0-4"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("grass, trees, road or water"), std::string::npos)
        << e.what();
  }
  // The method's three need no file; a value of 4 is then unknown, and the message says why.
  fs::remove(dir + "/classes.yaml");
  const Dataset three = Dataset::open(dir);
  EXPECT_EQ(three.classes(), common::ClassSet::method());
  try {
    three.labels("000000");
    ADD_FAILURE() << "label value 4 of the method's three was accepted";
  } catch (const common::FileFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("classes.yaml"), std::string::npos) << e.what();
  }
  // A malformed classes.yaml stops the dataset from opening, naming the file.
  std::ofstream(dir + "/classes.yaml") << "classes:\n  water:\n    value: 1\n";
  try {
    Dataset::open(dir);
    ADD_FAILURE() << "a classes.yaml of one class was accepted";
  } catch (const common::FileFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("classes.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 classes"), std::string::npos) << e.what();
  }
}

TEST(Dataset, MalformedFilesAreRefused) {
  const std::string dir = writeSmallDataset("malformed");
  { std::ofstream(dir + "/train.txt") << "000000\n000099\n"; }
  EXPECT_THROW(Dataset::open(dir).split("train"), common::FileFormatError);
  { std::ofstream(dir + "/poses.txt") << "1.0 2.0 3.0\n"; }
  EXPECT_THROW(Dataset::open(dir), common::FileFormatError);
  fs::remove(dir + "/poses.txt");
  { std::ofstream(dir + "/camera.yaml") << "image_width: 32\nimage_height: 24\n"; }
  try {
    Dataset::open(dir);
    FAIL() << "camera.yaml without camera_matrix accepted";
  } catch (const common::FileFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Dataset::open(freshDir("nothing_here")), common::FileFormatError);
}

std::string readError(const std::function<void()>& read) {
  try {
    read();
  } catch (const common::FileFormatError& e) {
    return e.what();
  }
  return "no error";
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(Dataset, LabelsOfAnotherTypeOrUnreadableAreRefused) {
  const std::string dir = writeSmallDataset("labeltypes");
  const Dataset d = Dataset::open(dir);
  cv::imwrite(dir + "/labels/000000.png", cv::Mat(24, 32, CV_16UC1, cv::Scalar(1)));
  cv::imwrite(dir + "/labels/000001.png", cv::Mat(24, 32, CV_8UC3, cv::Scalar(1, 1, 1)));
  writeBytes(dir + "/labels/000002.png", "");
  writeBytes(dir + "/labels/000003.png", "not a png at all");
  cv::Mat one_unknown(24, 32, CV_8UC1, cv::Scalar(2));
  one_unknown.at<std::uint8_t>(23, 31) = 4;
  cv::imwrite(dir + "/labels/000004.png", one_unknown);
  auto labels = [&](const std::string& name) { return readError([&] { d.labels(name); }); };
  EXPECT_NE(labels("000000").find("000000.png: labels must be an 8-bit single-channel PNG"),
            std::string::npos)
      << labels("000000");
  EXPECT_NE(labels("000001").find("000001.png: labels must be an 8-bit single-channel PNG"),
            std::string::npos)
      << labels("000001");
  EXPECT_NE(labels("000002").find("000002.png: not a readable image"), std::string::npos)
      << labels("000002");
  EXPECT_NE(labels("000003").find("000003.png: not a readable image"), std::string::npos)
      << labels("000003");
  EXPECT_NE(labels("000004").find("000004.png: unknown label value 4 (expected 0-3"),
            std::string::npos)
      << labels("000004");
}

TEST(Dataset, MissingLabelsFolderIsRefusedPerFrame) {
  const std::string dir = writeSmallDataset("nolabels");
  fs::remove_all(dir + "/labels");
  const Dataset d = Dataset::open(dir);
  EXPECT_EQ(d.image("000001").at<std::uint8_t>(0, 0), 10);
  const std::string message = readError([&] { d.labels("000001"); });
  EXPECT_NE(message.find("labels/000001.png: label image is missing"), std::string::npos)
      << message;
}

TEST(Dataset, BrokenImagesAreRefusedWithTheFileName) {
  const std::string dir = writeSmallDataset("badimages");
  std::vector<std::uint8_t> png;
  cv::imencode(".png", cv::Mat(24, 32, CV_8UC1, cv::Scalar(9)), png);
  writeBytes(dir + "/images/000001.png", std::string(png.begin(), png.begin() + png.size() / 2));
  writeBytes(dir + "/images/000002.png", "");
  cv::imwrite(dir + "/images/000003.png", cv::Mat(24, 32, CV_8UC3, cv::Scalar(30, 60, 90)));
  const Dataset d = Dataset::open(dir);
  for (const std::string name : {"000001", "000002"}) {
    const std::string image = readError([&] { d.image(name); });
    EXPECT_NE(image.find("images/" + name + ".png: missing or not a readable image"),
              std::string::npos)
        << image;
    // The labels need the image's size: refused naming the image, not the labels.
    const std::string labels = readError([&] { d.labels(name); });
    EXPECT_NE(labels.find("images/" + name + ".png"), std::string::npos) << labels;
  }
  // A colour frame is read as grayscale, as the folder format promises 8- or 16-bit gray.
  const cv::Mat gray = d.image("000003");
  EXPECT_EQ(gray.type(), CV_8UC1);
  EXPECT_EQ(gray.size(), cv::Size(32, 24));
  EXPECT_EQ(d.labels("000003").size(), gray.size());
}

TEST(Dataset, BadCameraAndPosesAreRefusedNamingTheProblem) {
  const std::string dir = writeSmallDataset("badcamera");
  const std::string camera = dir + "/camera.yaml";
  auto openError = [&] { return readError([&] { Dataset::open(dir); }); };
  writeBytes(camera,
             "image_width: 32\nimage_height: 24\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
             "  data: [0, 0, 16, 0, 0, 12, 0, 0, 1]\n");
  EXPECT_NE(openError().find("camera.yaml: camera intrinsics: fx = 0"), std::string::npos)
      << openError();
  writeBytes(camera,
             "image_width: 32\nimage_height: 24\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
             "  data: [.Nan, 0, 16, 0, 30, 12, 0, 0, 1]\n");
  EXPECT_NE(openError().find("nan: must be finite and > 0"), std::string::npos) << openError();
  writeBytes(camera,
             "image_width: 32\nimage_height: 24\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
             "  data: [30, 0, 16, 0, 30]\n");
  EXPECT_NE(openError().find("'camera_matrix.data' has 5 values, expected 9"), std::string::npos)
      << openError();
  fs::remove(camera);

  const std::string poses = dir + "/poses.txt";
  writeBytes(poses, "100 0 0 0 0 0 0 1\n100.1 0 0 nan 0 0 0 1\n");
  EXPECT_NE(openError().find("poses.txt:2: expected 'timestamp tx ty tz qx qy qz qw'"),
            std::string::npos)
      << openError();
  writeBytes(poses, "100 0 0 0 0 0 0 2\n");
  EXPECT_NE(openError().find("poses.txt:1: quaternion is not of unit length"), std::string::npos)
      << openError();
  std::string six_poses;
  for (int i = 0; i < 6; ++i) six_poses += std::to_string(100 + i) + " 0 0 0 0 0 0 1\n";
  writeBytes(poses, six_poses);
  EXPECT_NE(openError().find("has more poses than the 5 frames"), std::string::npos) << openError();
}

// Found by fuzz_dataset_reader: a camera.yaml whose camera_matrix is not a map (here made a
// string by NUL bytes, as in the fuzzer's input) or whose top level is not a map made OpenCV
// throw cv::Exception out of Dataset::open, and a key "://a" made its parser throw
// std::length_error (input minimised by hand).
TEST(Dataset, CameraYamlOfAnotherShapeIsRefused) {
  const std::string dir = writeSmallDataset("camerashape");
  const std::string camera = dir + "/camera.yaml";
  auto openError = [&] { return readError([&] { Dataset::open(dir); }); };
  writeBytes(camera, std::string("image_width: 16\nimage_height: 12\ncamera_matrix:\n  ") +
                         std::string(8, '\0') + "rows: 3\n  cols: 3\n  data: [1, 0, 7.5]\n");
  EXPECT_NE(openError().find("camera.yaml:6: holds a NUL byte"), std::string::npos) << openError();
  writeBytes(camera, "image_width: 16\nimage_height: 12\ncamera_matrix: 5\n");
  EXPECT_NE(openError().find("field 'camera_matrix' is missing or not a matrix"), std::string::npos)
      << openError();
  writeBytes(camera, "- 16\n- 12\n");
  EXPECT_NE(openError().find("camera.yaml: not a camera_info YAML"), std::string::npos)
      << openError();
  writeBytes(camera, "image_width: 16\nimage_height: 12\ncamera_matrix:\n  rows: 3\n  ://a: [1]\n");
  EXPECT_NE(openError().find("camera.yaml:7: expected 'key: value' or '- value'"),
            std::string::npos)
      << openError();
  writeBytes(camera, "image_width: 1e300\nimage_height: 12\n");
  EXPECT_NE(openError().find("'image_width' or 'image_height' is not a whole number"),
            std::string::npos)
      << openError();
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
  EXPECT_THROW(makeDriveSplit(10, 8, 5, 0), common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::offline::dataset
