// The dataset folder that every tool of the project reads, written by `ir_terrain simulate` and
// easy to make by hand from labelled frames:
//
//   images/NNNNNN.png   8- or 16-bit grayscale frames
//   labels/NNNNNN.png   8-bit labels of the same size: 0 unlabelled, then the class values:
//                       1 grass and small shrubs, 2 trees, 3 road, gravel and soil, unless
//   classes.yaml        (optional) names other classes (class_set_file.h)
//   camera.yaml         ROS camera_info YAML (optional; needed for tracking)
//   poses.txt           optional; one line per frame in name order:
//                       `timestamp tx ty tz qx qy qz qw`, world_T_camera (optical frame, REP-103)
//   train.txt test.txt  frame names (NNNNNN, one per line; '#' starts a comment)
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/stamped_pose.h"

namespace ir_terrain::offline::dataset {

/// Zero-padded frame name of an index: 12 -> "000012".
std::string frameName(int index);

class Dataset {
 public:
  /// Opens a dataset folder; throws FileFormatError naming the file when something present is
  /// malformed (missing optional files are fine, a missing images/ folder is not).
  static Dataset open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  /// Every frame that has an image, sorted by name.
  const std::vector<std::string>& frames() const { return frames_; }
  /// Frame names of a split: "train" or "test" reads <dir>/<split>.txt; any other value is taken
  /// as the path of a list file. Throws FileFormatError for unknown names or a missing file.
  std::vector<std::string> split(const std::string& split) const;

  /// The image as stored (CV_8UC1 or CV_16UC1); throws FileFormatError naming the file.
  cv::Mat image(const std::string& name) const;
  /// The label image (CV_8UC1, values 0..classes().size(), same size as the image); throws
  /// FileFormatError naming the file for a missing label, another size or an unknown value.
  cv::Mat labels(const std::string& name) const;

  const std::optional<common::CameraIntrinsics>& intrinsics() const { return intrinsics_; }
  /// classes.yaml's class set, or the method's three without one.
  const common::ClassSet& classes() const { return classes_; }
  /// Pose of a frame, if poses.txt has one.
  std::optional<common::StampedPose> pose(const std::string& name) const;

 private:
  std::string dir_;
  std::vector<std::string> frames_;
  std::optional<common::CameraIntrinsics> intrinsics_;
  common::ClassSet classes_;
  std::map<std::string, common::StampedPose> poses_;
};

/// Writes a dataset folder frame by frame.
class DatasetWriter {
 public:
  /// Creates dir/images and dir/labels, writes camera.yaml when the intrinsics are given and
  /// classes.yaml for a class set other than the method's.
  DatasetWriter(const std::string& dir, const std::optional<common::CameraIntrinsics>& intrinsics,
                const common::ClassSet& classes = common::ClassSet::method());

  void addFrame(int index, const cv::Mat& image, const cv::Mat& labels,
                const common::StampedPose& pose);
  /// A frame without labels yet (labels/ is left to fill), with its pose if it has one.
  void addImage(int index, const cv::Mat& image, const std::optional<common::StampedPose>& pose);
  void writeSplit(const std::string& split, const std::vector<int>& indices) const;
  /// Writes poses.txt for the frames added so far, in index order.
  void writePoses() const;

 private:
  std::string dir_;
  std::map<int, common::StampedPose> poses_;
};

/// A default split of a drive of `frames` frames: `test` frames spread evenly along it, and
/// `train` frames spread evenly over the rest, keeping `guard` frames between any training
/// frame and a test frame so that no test frame has a near-copy in the training set.
struct DriveSplit {
  std::vector<int> train, test;
};
/// `train` kEveryFreeFrame: every frame that the test frames and their guard bands leave.
constexpr int kEveryFreeFrame = -1;
DriveSplit makeDriveSplit(int frames, int train, int test, int guard);

/// Reads a label PNG and checks it against an image size and a class set (tests and tools share
/// this).
cv::Mat readLabelImage(const std::string& path, const cv::Size& expected_size,
                       const common::ClassSet& classes);

}  // namespace ir_terrain::offline::dataset
