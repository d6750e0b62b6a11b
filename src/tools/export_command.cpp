// `ir_terrain export`: a dataset folder from a rosbag of an IR drive (ros/bag_export.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "argument_parser.h"
#include "commands.h"
#include "ir_terrain/common/errors.h"
#ifdef IR_TERRAIN_WITH_ROSBAG
#include "ir_terrain/ros/bag_export.h"
#endif
#include "progress_bar.h"

namespace ir_terrain::tools {

int runExport(const Arguments& args) {
  ArgumentParser p(
      "export",
      "Writes a dataset folder from a recorded drive: images/ (the frames as recorded,\n"
      "8- or 16-bit), camera.yaml (its camera_info), poses.txt (with --pose-frame),\n"
      "train.txt and test.txt (a default split), and an empty labels/ to fill.");
  p.addOption("bag", "the rosbag to read", "");
  p.addOption("out", "the dataset folder to write (new, or empty)", "");
  p.addOption("image-topic",
              "sensor_msgs/Image or CompressedImage topic (default: the bag's only one; a raw "
              "topic's name finds its /compressed recording too)",
              "", true);
  p.addOption("camera-info-topic", "camera_info topic (default: beside the image topic)", "", true);
  p.addFlag("rectified", "the images are rectified: camera.yaml from camera_info's P, not K, D");
  p.addOption("pose-frame",
              "the camera's frame in the bag's tf, for poses.txt (e.g. ir_optical_gt of the "
              "simulator's bags, or ir_optical under a recorded odometry)",
              "", true);
  p.addOption("world-frame", "the frame of the poses (default: the root of --pose-frame's tree)",
              "", true);
  p.addOption("every", "every N-th image message", "1");
  p.addOption("min-motion",
              "METRES[,DEGREES]: a frame once the camera moved this far or turned this much "
              "since the last one (needs --pose-frame)",
              "", true);
  p.addOption("start", "seconds after the bag's start", "0");
  p.addOption("duration", "seconds to read (0: to the end)", "0");
  p.addOption("test", "test frames of the default split (-1: a tenth of the frames)", "-1");
  p.addOption("train", "training frames (-1: every frame the guard band leaves)", "-1");
  p.addOption("guard", "frames kept out of training on each side of a test frame", "1");
  if (!p.parse(args)) {
    std::printf("%s", p.usage().c_str());
    return 0;
  }
#ifndef IR_TERRAIN_WITH_ROSBAG
  throw UsageError(
      "ir_terrain export: reading bags needs rosbag, and this ir_terrain was built without ROS "
      "(the plain CMake build); build the catkin package for export");
#else
  ros_io::BagExportOptions o;
  o.bag = p.get("bag");
  o.out = p.get("out");
  if (p.has("image-topic")) o.image_topic = p.get("image-topic");
  if (p.has("camera-info-topic")) o.camera_info_topic = p.get("camera-info-topic");
  o.rectified = p.getFlag("rectified");
  if (p.has("pose-frame")) o.pose_frame = p.get("pose-frame");
  if (p.has("world-frame")) o.world_frame = p.get("world-frame");
  o.every = p.getInt("every");
  if (p.has("min-motion")) {
    const std::vector<double> motion = p.getDoubles("min-motion");
    if (motion.size() > 2) {
      throw UsageError("ir_terrain export: --min-motion = " + p.get("min-motion") +
                       ": expected METRES or METRES,DEGREES");
    }
    o.min_motion_m = motion[0];
    if (motion.size() == 2) o.min_motion_deg = motion[1];
  }
  o.start_s = p.getDouble("start");
  o.duration_s = p.getDouble("duration");
  o.test = p.getInt("test");
  o.train = p.getInt("train");
  o.guard = p.getInt("guard");
  try {
    o.validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain export: ") + e.what());
  }

  std::unique_ptr<ProgressBar> progress;
  const ros_io::BagExportResult r = ros_io::exportBag(o, [&](int done, int total) {
    if (!progress) progress = std::make_unique<ProgressBar>("export", total);
    progress->update(done);
  });
  if (progress) progress->finish();
  std::printf("export: %d frames of %d messages on %s (%s, %dx%d %s) -> %s/images\n", r.frames,
              r.messages, r.image_topic.c_str(), r.image_type.c_str(), r.size.width, r.size.height,
              r.encoding.c_str(), o.out.c_str());
  if (r.camera_yaml) {
    std::printf("export: camera.yaml from %s\n", r.camera_info_topic.c_str());
  } else {
    std::printf("export: no camera.yaml (%s); tracking needs one, segmentation does not\n",
                r.camera_info_problem.c_str());
  }
  if (!o.pose_frame.empty()) {
    std::printf("export: poses.txt: %s in %s\n", o.pose_frame.c_str(), r.world_frame.c_str());
    if (r.poses_static) {
      std::printf(
          "export: warning: the pose of %s in %s never changes (only static transforms join "
          "them): give the frame of a recorded odometry or ground truth (--world-frame, e.g. "
          "odom; --pose-frame)\n",
          o.pose_frame.c_str(), r.world_frame.c_str());
    }
    if (r.without_pose > 0) {
      std::printf("export: %d frames left out without a pose (the first: %s)\n", r.without_pose,
                  r.first_pose_problem.c_str());
    }
  }
  std::printf(
      "export: split %zu training and %zu test frames (train.txt, test.txt); label them in "
      "%s/labels (README, \"Train on your own drive\")\n",
      r.split.train.size(), r.split.test.size(), o.out.c_str());
  return 0;
#endif
}

}  // namespace ir_terrain::tools
