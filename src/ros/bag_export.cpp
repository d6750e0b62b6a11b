#include "ir_terrain/ros/bag_export.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/ros/camera_info_conversion.h"
#include "ir_terrain/ros/image_conversion.h"

namespace ir_terrain::ros_io {
namespace {

namespace fs = std::filesystem;
using common::InvalidInput;

constexpr char kImageType[] = "sensor_msgs/Image";
constexpr char kCompressedType[] = "sensor_msgs/CompressedImage";

void openBag(rosbag::Bag& bag, const std::string& path) {
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw common::FileFormatError(path + ": cannot read the bag (" + e.what() + ")");
  }
}

std::vector<BagTopic> imageTopicsOf(const rosbag::Bag& bag) {
  std::vector<BagTopic> topics;
  rosbag::View view(bag);
  for (const rosbag::ConnectionInfo* c : view.getConnections()) {
    if (c->datatype != kImageType && c->datatype != kCompressedType) continue;
    const auto known = std::find_if(topics.begin(), topics.end(),
                                    [&](const BagTopic& t) { return t.name == c->topic; });
    if (known == topics.end()) topics.push_back({c->topic, c->datatype, 0});
  }
  for (BagTopic& t : topics) {
    t.messages = static_cast<int>(rosbag::View(bag, rosbag::TopicQuery(t.name)).size());
  }
  std::sort(topics.begin(), topics.end(),
            [](const BagTopic& a, const BagTopic& b) { return a.name < b.name; });
  return topics;
}

std::string listed(const std::vector<BagTopic>& topics) {
  if (topics.empty())
    return "the bag has no sensor_msgs/Image or sensor_msgs/CompressedImage topic";
  std::string text = "its image topics: ";
  for (size_t i = 0; i < topics.size(); ++i) {
    text += (i ? ", " : "") + topics[i].name + " (" + topics[i].type + ", " +
            std::to_string(topics[i].messages) + " messages)";
  }
  return text;
}

BagTopic chooseImageTopic(const std::string& bag, const std::string& wanted,
                          const std::vector<BagTopic>& topics) {
  if (wanted.empty()) {
    if (topics.size() == 1) return topics.front();
    throw InvalidInput(
        bag + ": " +
        (topics.empty() ? listed(topics)
                        : "several image topics, choose one (--image-topic); " + listed(topics)));
  }
  for (const std::string& name : {wanted, wanted + "/compressed"}) {
    for (const BagTopic& t : topics) {
      if (t.name == name) return t;
    }
  }
  throw InvalidInput(bag + ": no image topic '" + wanted + "'; " + listed(topics));
}

// /ir/image_raw and /ir/image_raw/compressed -> /ir/camera_info, as image_transport pairs them.
std::string cameraInfoBeside(std::string image_topic) {
  const std::string compressed = "/compressed";
  if (image_topic.size() > compressed.size() &&
      image_topic.compare(image_topic.size() - compressed.size(), compressed.size(), compressed) ==
          0) {
    image_topic.erase(image_topic.size() - compressed.size());
  }
  const size_t slash = image_topic.rfind('/');
  return slash == std::string::npos ? "camera_info"  // a relative topic, beside it
                                    : image_topic.substr(0, slash) + "/camera_info";
}

// The intrinsics of the first camera_info, or why there are none.
std::optional<common::CameraIntrinsics> readIntrinsics(const rosbag::Bag& bag,
                                                       const std::string& topic, bool rectified,
                                                       std::string* problem) {
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    const auto info = m.instantiate<sensor_msgs::CameraInfo>();
    if (!info) continue;
    try {
      return intrinsicsFromCameraInfo(*info, rectified);
    } catch (const common::Error& e) {
      *problem = topic + ": " + e.what();
      return std::nullopt;
    }
  }
  *problem = "no sensor_msgs/CameraInfo on " + topic;
  return std::nullopt;
}

// Every /tf and /tf_static message of the bag, for lookups at any time of it.
void loadTransforms(const rosbag::Bag& bag, tf2::BufferCore& buffer) {
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}));
  for (const rosbag::MessageInstance& m : view) {
    const auto msg = m.instantiate<tf2_msgs::TFMessage>();
    if (!msg) continue;
    const bool is_static = m.getTopic() == "/tf_static";
    for (const geometry_msgs::TransformStamped& t : msg->transforms) {
      buffer.setTransform(t, "bag", is_static);
    }
  }
}

std::string rootOf(const tf2::BufferCore& buffer, std::string frame) {
  std::string parent;
  for (int depth = 0; depth < 100 && buffer._getParent(frame, ros::Time(0), parent); ++depth) {
    frame = parent;
  }
  return frame;
}

struct Frame {
  cv::Mat image;
  std::string encoding;
  ros::Time stamp;
};

Frame decode(const rosbag::MessageInstance& m) {
  Frame f;
  if (const auto raw = m.instantiate<sensor_msgs::Image>()) {
    f.image = monoImage(*raw).clone();  // a view of the message, which goes with this scope
    f.encoding = raw->encoding;
    f.stamp = raw->header.stamp;
  } else if (const auto compressed = m.instantiate<sensor_msgs::CompressedImage>()) {
    f.image = decodeCompressedImage(*compressed);
    f.encoding = compressed->format;
    f.stamp = compressed->header.stamp;
  } else {
    throw InvalidInput("not an image message on " + m.getTopic() + " (" + m.getDataType() + ")");
  }
  if (f.stamp.isZero()) f.stamp = m.getTime();  // a driver without stamps: when it was recorded
  return f;
}

std::string describe(const cv::Mat& image, const std::string& encoding) {
  return std::to_string(image.cols) + "x" + std::to_string(image.rows) + " " + encoding;
}

bool holdsFiles(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return false;
  if (!fs::is_directory(dir, ec)) return true;
  return fs::directory_iterator(dir, ec) != fs::directory_iterator();
}

// The dataset is written beside the output folder and moved there when complete: an export
// that fails leaves nothing behind.
struct StagingFolder {
  fs::path path;
  bool kept = false;
  ~StagingFolder() {
    std::error_code ec;
    if (!kept) fs::remove_all(path, ec);
  }
};

}  // namespace

void BagExportOptions::validate() const {
  if (bag.empty()) common::failParameter("bag", "''", "a bag file is needed");
  if (out.empty()) common::failParameter("out", "''", "an output folder is needed");
  common::requireRange("BagExportOptions", "every", every, 1, 1e9);
  common::requireRange("BagExportOptions", "min_motion_m", min_motion_m, 0, 1e9);
  common::requireRange("BagExportOptions", "min_motion_deg", min_motion_deg, 0, 180);
  common::requireRange("BagExportOptions", "start_s", start_s, 0, 1e9);
  common::requireRange("BagExportOptions", "duration_s", duration_s, 0, 1e9);
  common::requireRange("BagExportOptions", "test", test, -1, 1e9);
  common::requireRange("BagExportOptions", "train", train, -1, 1e9);
  common::requireRange("BagExportOptions", "guard", guard, 0, 1e9);
  if ((min_motion_m > 0 || min_motion_deg > 0) && pose_frame.empty()) {
    common::failParameter(
        "BagExportOptions.min_motion",
        common::formatValue(min_motion_m) + " m, " + common::formatValue(min_motion_deg) + " deg",
        "motion selection needs the camera's poses (a pose frame)");
  }
}

std::vector<BagTopic> imageTopics(const std::string& path) {
  rosbag::Bag bag;
  openBag(bag, path);
  return imageTopicsOf(bag);
}

BagExportResult exportBag(const BagExportOptions& options,
                          const std::function<void(int, int)>& progress) {
  options.validate();
  rosbag::Bag bag;
  openBag(bag, options.bag);
  BagExportResult result;
  const BagTopic topic = chooseImageTopic(options.bag, options.image_topic, imageTopicsOf(bag));
  result.image_topic = topic.name;
  result.image_type = topic.type;
  fs::path out = fs::path(options.out).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();  // "my_drive/"
  if (holdsFiles(out)) {
    throw common::FileFormatError(out.string() +
                                  " is not empty: export into a new or an empty folder");
  }
  StagingFolder staging{out.string() + ".partial"};
  std::error_code ec;
  fs::remove_all(staging.path, ec);  // what an export killed before its end left

  result.camera_info_topic =
      options.camera_info_topic.empty() ? cameraInfoBeside(topic.name) : options.camera_info_topic;
  std::optional<common::CameraIntrinsics> intrinsics =
      readIntrinsics(bag, result.camera_info_topic, options.rectified, &result.camera_info_problem);

  const ros::Time bag_start = rosbag::View(bag).getBeginTime();
  // Long enough to keep every transform of the bag (not DURATION_MAX: tf2 adds it to stamps).
  tf2::BufferCore transforms(rosbag::View(bag).getEndTime() - bag_start + ros::Duration(60));
  if (!options.pose_frame.empty()) {
    loadTransforms(bag, transforms);
    if (!transforms._frameExists(options.pose_frame)) {
      throw InvalidInput(options.bag + ": no tf frame '" + options.pose_frame +
                         "' in /tf or /tf_static; the bag's frames:\n" +
                         transforms.allFramesAsString());
    }
    result.world_frame =
        options.world_frame.empty() ? rootOf(transforms, options.pose_frame) : options.world_frame;
  }

  const ros::Time begin = bag_start + ros::Duration(options.start_s);
  const ros::Time end =
      options.duration_s > 0 ? begin + ros::Duration(options.duration_s) : ros::TIME_MAX;
  rosbag::View images(bag, rosbag::TopicQuery(topic.name), begin, end);
  const int total = static_cast<int>(images.size());

  std::optional<offline::dataset::DatasetWriter> writer;
  std::optional<Eigen::Isometry3d> last_taken, first_pose;
  bool pose_changed = false;
  int poses = 0;
  const bool by_motion = options.min_motion_m > 0 || options.min_motion_deg > 0;
  for (const rosbag::MessageInstance& m : images) {
    const int number = result.messages++;
    if (progress) progress(result.messages, total);
    if (number % options.every != 0) continue;
    const Frame frame = decode(m);
    if (result.frames == 0 && result.size.empty()) {
      result.size = frame.image.size();
      result.depth = frame.image.depth();
      result.encoding = frame.encoding;
    } else if (frame.image.size() != result.size || frame.image.depth() != result.depth ||
               frame.encoding != result.encoding) {
      throw InvalidInput(
          topic.name + " message " + std::to_string(number + 1) + " (stamp " +
          std::to_string(frame.stamp.toSec()) + ") is " + describe(frame.image, frame.encoding) +
          ", the frames before it " +
          describe(cv::Mat(result.size, CV_MAKETYPE(result.depth, 1)), result.encoding) +
          ": a dataset holds frames of one size and encoding");
    }

    std::optional<common::StampedPose> pose;
    if (!options.pose_frame.empty()) {
      try {
        const geometry_msgs::TransformStamped t =
            transforms.lookupTransform(result.world_frame, options.pose_frame, frame.stamp);
        pose = common::StampedPose{frame.stamp.toSec(), tf2::transformToEigen(t)};
      } catch (const tf2::TransformException& e) {
        if (result.without_pose++ == 0) result.first_pose_problem = e.what();
        continue;
      }
      ++poses;
      if (!first_pose) first_pose = pose->world_T_camera;
      pose_changed = pose_changed || !pose->world_T_camera.isApprox(*first_pose, 1e-12);
      if (by_motion && last_taken) {
        const Eigen::Isometry3d step = last_taken->inverse() * pose->world_T_camera;
        const double metres = step.translation().norm();
        const double degrees = Eigen::AngleAxisd(step.linear()).angle() * 180.0 / M_PI;
        const bool moved = (options.min_motion_m > 0 && metres >= options.min_motion_m) ||
                           (options.min_motion_deg > 0 && degrees >= options.min_motion_deg);
        if (!moved) continue;
      }
      last_taken = pose->world_T_camera;
    }

    if (!writer) {
      if (intrinsics && cv::Size(intrinsics->width, intrinsics->height) != result.size) {
        result.camera_info_problem =
            result.camera_info_topic + " is for " + std::to_string(intrinsics->width) + "x" +
            std::to_string(intrinsics->height) + " images, the frames are " +
            describe(frame.image, frame.encoding);
        intrinsics.reset();
      }
      writer.emplace(staging.path.string(), intrinsics);
      result.camera_yaml = intrinsics.has_value();
    }
    writer->addImage(result.frames++, frame.image, pose);
  }
  result.poses_static = poses > 1 && !pose_changed;
  if (result.frames == 0) {
    throw InvalidInput(options.bag + ": no frame to export from " + topic.name + " (" +
                       std::to_string(result.messages) + " messages in the time window" +
                       (result.without_pose ? ", " + std::to_string(result.without_pose) +
                                                  " without a pose: " + result.first_pose_problem
                                            : std::string()) +
                       ")");
  }

  const int test = options.test >= 0
                       ? options.test
                       : std::max(1, static_cast<int>(std::lround(result.frames / 10.0)));
  const int train = options.train >= 0 ? options.train : offline::dataset::kEveryFreeFrame;
  result.split = offline::dataset::makeDriveSplit(result.frames, train, test, options.guard);
  writer->writeSplit("train", result.split.train);
  writer->writeSplit("test", result.split.test);
  if (!options.pose_frame.empty()) writer->writePoses();
  fs::remove(out, ec);  // an empty folder, or none
  fs::rename(staging.path, out, ec);
  if (ec) {
    throw common::FileFormatError(out.string() + ": cannot move the export there from " +
                                  staging.path.string() + " (" + ec.message() + ")");
  }
  staging.kept = true;
  return result;
}

}  // namespace ir_terrain::ros_io
