#include "ir_terrain/offline/dataset/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/class_set_file.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/common/terrain_class.h"

namespace fs = std::filesystem;

namespace ir_terrain::offline::dataset {

std::string frameName(int index) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "%06d", index);
  return buffer;
}

namespace {

std::vector<std::string> readNameList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw common::FileFormatError(path + ": split file cannot be opened");
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    line.erase(0, line.find_first_not_of(" \t\r"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty()) continue;
    // Accept "000012", "000012.png" and "images/000012.png".
    names.push_back(fs::path(line).stem().string());
  }
  return names;
}

void readPoses(const std::string& path, const std::vector<std::string>& frames,
               std::map<std::string, common::StampedPose>* poses) {
  std::ifstream in(path);
  if (!in) return;
  std::string line;
  size_t index = 0;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double v[8];
    for (double& x : v) {
      if (!(fields >> x) || !std::isfinite(x)) {
        throw common::FileFormatError(
            path + ":" + std::to_string(line_number) +
            ": expected 'timestamp tx ty tz qx qy qz qw' (8 finite numbers)");
      }
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw common::FileFormatError(path + ":" + std::to_string(line_number) +
                                    ": quaternion is not of unit length (norm " +
                                    std::to_string(q.norm()) + ")");
    }
    if (index >= frames.size()) {
      throw common::FileFormatError(path + ": has more poses than the " +
                                    std::to_string(frames.size()) + " frames in images/");
    }
    common::StampedPose pose;
    pose.stamp = v[0];
    pose.world_T_camera.linear() = q.normalized().toRotationMatrix();
    pose.world_T_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    (*poses)[frames[index++]] = pose;
  }
}

}  // namespace

Dataset Dataset::open(const std::string& dir) {
  Dataset d;
  d.dir_ = dir;
  const fs::path images = fs::path(dir) / "images";
  if (!fs::is_directory(images)) {
    throw common::FileFormatError(dir + ": not a dataset folder (no images/ folder inside)");
  }
  for (const auto& entry : fs::directory_iterator(images)) {
    if (entry.path().extension() == ".png") d.frames_.push_back(entry.path().stem().string());
  }
  std::sort(d.frames_.begin(), d.frames_.end());
  if (d.frames_.empty()) throw common::FileFormatError(images.string() + ": holds no .png image");
  const fs::path camera = fs::path(dir) / "camera.yaml";
  if (fs::exists(camera)) d.intrinsics_ = common::readCameraYaml(camera.string());
  const fs::path classes = fs::path(dir) / "classes.yaml";
  if (fs::exists(classes)) d.classes_ = common::readClassSetYaml(classes.string());
  readPoses((fs::path(dir) / "poses.txt").string(), d.frames_, &d.poses_);
  return d;
}

std::vector<std::string> Dataset::split(const std::string& split) const {
  std::string path = split;
  if (split == "train" || split == "test") path = (fs::path(dir_) / (split + ".txt")).string();
  const auto names = readNameList(path);
  const std::set<std::string> known(frames_.begin(), frames_.end());
  for (const auto& n : names) {
    if (!known.count(n)) {
      throw common::FileFormatError(path + ": frame '" + n + "' has no image in " + dir_ +
                                    "/images");
    }
  }
  if (names.empty()) throw common::FileFormatError(path + ": lists no frame");
  return names;
}

cv::Mat Dataset::image(const std::string& name) const {
  const std::string path = (fs::path(dir_) / "images" / (name + ".png")).string();
  cv::Mat img = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw common::FileFormatError(path + ": missing or not a readable image");
  if (img.type() != CV_8UC1 && img.type() != CV_16UC1) {
    throw common::FileFormatError(path + ": must be 8- or 16-bit grayscale");
  }
  return img;
}

cv::Mat readLabelImage(const std::string& path, const cv::Size& expected_size,
                       const common::ClassSet& classes) {
  if (!fs::exists(path)) throw common::FileFormatError(path + ": label image is missing");
  cv::Mat labels = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (labels.empty()) throw common::FileFormatError(path + ": not a readable image");
  if (labels.type() != CV_8UC1) {
    throw common::FileFormatError(path + ": labels must be an 8-bit single-channel PNG");
  }
  if (labels.size() != expected_size) {
    throw common::FileFormatError(path + ": labels are " + std::to_string(labels.cols) + "x" +
                                  std::to_string(labels.rows) + " but the image is " +
                                  std::to_string(expected_size.width) + "x" +
                                  std::to_string(expected_size.height));
  }
  double max_value = 0;
  cv::minMaxLoc(labels, nullptr, &max_value);
  if (max_value > classes.size()) {
    throw common::FileFormatError(path + ": unknown label value " + std::to_string(int(max_value)) +
                                  " (expected 0-" + std::to_string(classes.size()) + ": 0 " +
                                  "unlabelled, then " + classes.listOfNames() +
                                  "; classes.yaml sets other classes)");
  }
  return labels;
}

cv::Mat Dataset::labels(const std::string& name) const {
  const std::string image_path = (fs::path(dir_) / "images" / (name + ".png")).string();
  cv::Mat header = cv::imread(image_path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (header.empty())
    throw common::FileFormatError(image_path + ": missing or not a readable image");
  return readLabelImage((fs::path(dir_) / "labels" / (name + ".png")).string(), header.size(),
                        classes_);
}

std::optional<common::StampedPose> Dataset::pose(const std::string& name) const {
  const auto it = poses_.find(name);
  if (it == poses_.end()) return std::nullopt;
  return it->second;
}

DatasetWriter::DatasetWriter(const std::string& dir,
                             const std::optional<common::CameraIntrinsics>& intrinsics,
                             const common::ClassSet& classes)
    : dir_(dir) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "images", ec);
  fs::create_directories(fs::path(dir) / "labels", ec);
  if (ec)
    throw common::FileFormatError(dir + ": cannot create the dataset folder (" + ec.message() +
                                  ")");
  if (intrinsics) common::writeCameraYaml((fs::path(dir) / "camera.yaml").string(), *intrinsics);
  // The method's three need no file (and a folder without one reads as them).
  if (classes != common::ClassSet::method())
    common::writeClassSetYaml((fs::path(dir) / "classes.yaml").string(), classes);
}

namespace {

void writePng(const fs::path& path, const cv::Mat& image) {
  const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 3};
  if (!cv::imwrite(path.string(), image, png)) {
    throw common::FileFormatError(path.string() + ": cannot be written");
  }
}

}  // namespace

void DatasetWriter::addFrame(int index, const cv::Mat& image, const cv::Mat& labels,
                             const common::StampedPose& pose) {
  addImage(index, image, pose);
  writePng(fs::path(dir_) / "labels" / (frameName(index) + ".png"), labels);
}

void DatasetWriter::addImage(int index, const cv::Mat& image,
                             const std::optional<common::StampedPose>& pose) {
  writePng(fs::path(dir_) / "images" / (frameName(index) + ".png"), image);
  if (pose) poses_[index] = *pose;
}

void DatasetWriter::writeSplit(const std::string& split, const std::vector<int>& indices) const {
  const std::string path = (fs::path(dir_) / (split + ".txt")).string();
  std::ofstream out(path);
  for (int i : indices) out << frameName(i) << "\n";
  if (!out) throw common::FileFormatError(path + ": cannot be written");
}

void DatasetWriter::writePoses() const {
  const std::string path = (fs::path(dir_) / "poses.txt").string();
  std::ofstream out(path);
  out << "# timestamp tx ty tz qx qy qz qw  (world_T_camera, optical frame, one line per frame)\n";
  out << std::fixed;
  for (const auto& [index, pose] : poses_) {
    const Eigen::Quaterniond q(pose.world_T_camera.linear());
    const Eigen::Vector3d t = pose.world_T_camera.translation();
    out << std::setprecision(6) << pose.stamp << std::setprecision(6) << " " << t.x() << " "
        << t.y() << " " << t.z() << std::setprecision(9) << " " << q.x() << " " << q.y() << " "
        << q.z() << " " << q.w() << "\n";
  }
  if (!out) throw common::FileFormatError(path + ": cannot be written");
}

DriveSplit makeDriveSplit(int frames, int train, int test, int guard) {
  if (frames < 1) common::failParameter("frames", common::formatValue(frames), "must be >= 1");
  if ((train < 0 && train != kEveryFreeFrame) || test < 0 || std::max(train, 0) + test > frames) {
    const std::string training =
        train == kEveryFreeFrame ? std::string() : std::to_string(train) + " training and ";
    throw common::InvalidParameter("split of " + training + std::to_string(test) +
                                   " test frames does not fit in " + std::to_string(frames) +
                                   " frames");
  }
  DriveSplit split;
  std::vector<bool> blocked(frames, false);
  for (int i = 0; i < test; ++i) {
    const int f = std::min(frames - 1, static_cast<int>((i + 0.5) * frames / test));
    split.test.push_back(f);
    for (int g = std::max(0, f - guard); g <= std::min(frames - 1, f + guard); ++g)
      blocked[g] = true;
  }
  std::vector<int> free;
  for (int f = 0; f < frames; ++f) {
    if (!blocked[f]) free.push_back(f);
  }
  // Too short a drive for the guard band: every frame that is not a test frame.
  if (static_cast<int>(free.size()) < train || (train == kEveryFreeFrame && free.empty())) {
    free.clear();
    for (int f = 0; f < frames; ++f) {
      if (std::find(split.test.begin(), split.test.end(), f) == split.test.end()) free.push_back(f);
    }
  }
  if (train == kEveryFreeFrame) {
    split.train = free;
    return split;
  }
  for (int i = 0; i < train && !free.empty(); ++i) {
    split.train.push_back(free[static_cast<size_t>((i + 0.5) * free.size() / train)]);
  }
  return split;
}

}  // namespace ir_terrain::offline::dataset
