// A dataset folder (offline/dataset/dataset.h) from a recorded drive: the frames of one image
// topic of a rosbag (raw or compressed, 8- or 16-bit, as recorded), its camera_info as
// camera.yaml, the camera's poses from the bag's tf as poses.txt, a default split and an empty
// labels/ to fill. `ir_terrain export` runs it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/offline/dataset/dataset.h"

namespace ir_terrain::ros_io {

struct BagExportOptions {
  std::string bag;  ///< the bag file
  std::string out;  ///< the dataset folder to write: new, or empty
  /// sensor_msgs/Image or sensor_msgs/CompressedImage; empty: the bag's only image topic. A raw
  /// topic's name finds its compressed recording too (/ir/image_raw -> /ir/image_raw/compressed).
  std::string image_topic;
  /// Empty: camera_info beside the image (/ir/image_raw -> /ir/camera_info).
  std::string camera_info_topic;
  bool rectified = false;  ///< rectified images: camera.yaml from camera_info's P, not K and D
  /// The camera's frame in the bag's tf, e.g. the simulator's ir_optical_gt or a recorded
  /// odometry's ir_optical; empty: no poses.txt.
  std::string pose_frame;
  std::string world_frame;    ///< the poses' frame; empty: the root of pose_frame's tf tree
  int every = 1;              ///< every N-th image message
  double min_motion_m = 0;    ///< with min_motion_deg: a frame once the camera moved this far
  double min_motion_deg = 0;  ///< ... or turned this much since the last one (needs poses)
  double start_s = 0;         ///< from this many seconds after the bag's start
  double duration_s = 0;      ///< for this many seconds (0: to the end)
  int test = -1;              ///< test frames of the default split (-1: a tenth, at least 1)
  int train = -1;             ///< training frames (-1: every frame the guard band leaves)
  int guard = 1;              ///< frames kept out of training on each side of a test frame

  /// Throws common::InvalidParameter naming the option and its value.
  void validate() const;
};

struct BagExportResult {
  std::string image_topic, image_type;  ///< the topic read, its message type
  std::string encoding;                 ///< of its first frame ("mono8", "mono16; png compressed")
  cv::Size size;                        ///< every frame's size
  int depth = CV_8U;                    ///< CV_8U or CV_16U, as stored
  int messages = 0;                     ///< image messages in the time window
  int frames = 0;                       ///< frames written
  int without_pose = 0;                 ///< left out: tf had no pose of theirs
  std::string camera_info_topic;        ///< the topic read for camera.yaml
  bool camera_yaml = false;             ///< camera.yaml written
  std::string camera_info_problem;      ///< why not: no message, a refused camera_info, its size
  std::string world_frame;              ///< of poses.txt, when written
  std::string first_pose_problem;       ///< tf's answer for the first frame without a pose
  /// Every pose looked up was the first: only static transforms join the pose frame to the world
  /// frame (e.g. the mounting base_link -> ir_optical, without a recorded odom -> base_link).
  bool poses_static = false;
  offline::dataset::DriveSplit split;
};

/// A topic of a bag with its message type and count.
struct BagTopic {
  std::string name, type;
  int messages = 0;
};

/// The bag's sensor_msgs/Image and sensor_msgs/CompressedImage topics. Throws FileFormatError
/// for a bag that cannot be read.
std::vector<BagTopic> imageTopics(const std::string& bag);

/// Writes the dataset folder (in `out`.partial, moved to `out` when complete: a failed export
/// leaves nothing); `progress(done, total)` is called as each image message of the window is
/// read. Throws common::InvalidParameter for bad options, and common::InvalidInput or
/// FileFormatError naming the problem: an image topic that is missing or ambiguous (the bag's
/// image topics listed), motion selection without poses, a frame whose size or encoding differs
/// from the first (named by its number and stamp), an image that cannot be decoded, an output
/// folder that is not empty, no frame in the window, a split that does not fit the frames.
BagExportResult exportBag(const BagExportOptions& options,
                          const std::function<void(int done, int total)>& progress = {});

}  // namespace ir_terrain::ros_io
