// Checks what the terrain nodelet publishes for the simulated drive: one label image per input
// frame with the input's header, the label values of the dataset's classes (its classes.yaml:
// four on the drive with ponds) in their colours, every class of the ground truth predicted,
// and labels close to the ground truth of the dataset the bag was rendered with; and the camera pose on tf (odom -> ir_optical) against
// the ground truth in the bag (world -> ir_optical_gt). The bag starts paused
// (terrain_nodelet.test) and is resumed once the nodelet is up and connected to the player, and
// every subscription here to the nodelet or the player.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>
#include <vector>

#include <cv_bridge/cv_bridge.h>

#include "ir_terrain/TerrainFeatures.h"
#include "ir_terrain/TerrainStatus.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/evaluation/segmentation_evaluation.h"
#include "wait_for.h"

namespace {

using ir_terrain::test::connected;
using ir_terrain::test::setPlaybackPaused;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

TEST(TerrainNodelet, PublishesLabelsCloseToTheGroundTruthForEveryFrame) {
  ros::NodeHandle nh, pnh("~");
  const std::string dataset_dir = pnh.param<std::string>("dataset", "");
  // Frames to expect: as many as the bag holds (some bags have frames dropped on purpose).
  int expected_frames = pnh.param("expected_frames", 60);
  const std::string bag_path = pnh.param<std::string>("bag", "");
  // The topics the player plays that matter here: the camera's to the nodelet, /tf to this test
  // (not /tf_static, which nobody here listens to).
  std::vector<std::string> bag_topics = {"/ir/image_raw", "/ir/camera_info", "/tf"};
  if (!bag_path.empty()) {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    expected_frames =
        static_cast<int>(rosbag::View(bag, rosbag::TopicQuery(std::vector<std::string>{
                                               "/ir/image_raw", "/ir/image_raw/compressed"}))
                             .size());
    bag_topics.clear();
    for (const rosbag::ConnectionInfo* c : rosbag::View(bag).getConnections()) {
      if (c->topic.rfind("/ir/", 0) == 0 || c->topic == "/tf") bag_topics.push_back(c->topic);
    }
  }
  const double max_mean_error = pnh.param("max_mean_error", 0.35);
  const ir_terrain::offline::dataset::Dataset dataset =
      ir_terrain::offline::dataset::Dataset::open(dataset_dir);
  // Frame of each stamp, from poses.txt.
  std::map<long, std::string> frame_of_stamp;
  for (const auto& name : dataset.frames()) {
    frame_of_stamp[std::lround(dataset.pose(name)->stamp * 1000)] = name;
  }

  std::mutex mutex;
  std::map<std::string, sensor_msgs::ImageConstPtr> labels, colours, confidences;
  auto record = [&](std::map<std::string, sensor_msgs::ImageConstPtr>& into) {
    return [&, target = &into](const sensor_msgs::ImageConstPtr& msg) {
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = frame_of_stamp.find(std::lround(msg->header.stamp.toSec() * 1000));
      (*target)[it == frame_of_stamp.end() ? "unknown stamp" : it->second] = msg;
    };
  };
  auto labels_sub = nh.subscribe<sensor_msgs::Image>("labels", 100, record(labels));
  auto colour_sub = nh.subscribe<sensor_msgs::Image>("labels_color", 100, record(colours));
  auto confidence_sub = nh.subscribe<sensor_msgs::Image>("confidence", 100, record(confidences));
  // The label images' camera_info (beside them): the input's, cropped as the labels are.
  std::map<long, sensor_msgs::CameraInfoConstPtr> label_infos;
  auto label_info_sub = nh.subscribe<sensor_msgs::CameraInfo>(
      "camera_info", 100, [&](const sensor_msgs::CameraInfoConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        label_infos[std::lround(m->header.stamp.toSec() * 1000)] = m;
      });
  std::map<long, ir_terrain::TerrainFeaturesConstPtr> features;
  std::map<long, ir_terrain::TerrainStatusConstPtr> statuses;
  auto features_sub = nh.subscribe<ir_terrain::TerrainFeatures>(
      "features", 100, [&](const ir_terrain::TerrainFeaturesConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        features[std::lround(m->header.stamp.toSec() * 1000)] = m;
      });
  auto status_sub = nh.subscribe<ir_terrain::TerrainStatus>(
      "status", 100, [&](const ir_terrain::TerrainStatusConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        statuses[std::lround(m->header.stamp.toSec() * 1000)] = m;
      });
  std::map<long, Eigen::Isometry3d> estimated, truth_pose;
  auto tf_sub =
      nh.subscribe<tf2_msgs::TFMessage>("/tf", 200, [&](const tf2_msgs::TFMessageConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& t : m->transforms) {
          const long key = std::lround(t.header.stamp.toSec() * 1000);
          if (t.header.frame_id == "odom" && t.child_frame_id == "ir_optical") {
            estimated[key] = tf2::transformToEigen(t);
          } else if (t.header.frame_id == "world" && t.child_frame_id == "ir_optical_gt") {
            truth_pose[key] = tf2::transformToEigen(t);
          }
        }
      });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(waitForNodelet("/manager", "/terrain",
                             {"/labels", "/labels_color", "/confidence", "/features", "/status"},
                             {"/terrain/reload_model"}, 30.0));
  const std::string me = ros::this_node::getName();
  for (const std::string& topic : bag_topics) {
    const std::string subscriber = topic.rfind("/ir/", 0) == 0 ? "/manager" : me;
    ASSERT_TRUE(waitFor([&] { return connected("/player", topic, subscriber); }, 30.0,
                        "the player connected to " + subscriber + " on " + topic));
  }
  ASSERT_TRUE(waitFor(
      [&] {
        return labels_sub.getNumPublishers() > 0 && colour_sub.getNumPublishers() > 0 &&
               confidence_sub.getNumPublishers() > 0 && label_info_sub.getNumPublishers() > 0 &&
               features_sub.getNumPublishers() > 0 && status_sub.getNumPublishers() > 0 &&
               connected("/manager", "/tf", me);
      },
      30.0, "our subscribers of the nodelet's outputs (and its /tf) connected"));
  ASSERT_TRUE(setPlaybackPaused(false, 30.0));
  // Every output of every frame: the label images, and the features, status and pose the nodelet
  // publishes after them.
  EXPECT_TRUE(waitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        const int n = expected_frames;
        return static_cast<int>(labels.size()) >= n && static_cast<int>(colours.size()) >= n &&
               static_cast<int>(confidences.size()) >= n &&
               static_cast<int>(label_infos.size()) >= n &&
               static_cast<int>(features.size()) >= n && static_cast<int>(statuses.size()) >= n &&
               static_cast<int>(estimated.size()) >= n;
      },
      100.0, "the outputs of all " + std::to_string(expected_frames) + " frames"));
  spinner.stop();

  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(labels.count("unknown stamp"), 0u) << "a label image with a stamp of no input frame";
  ASSERT_EQ(static_cast<int>(labels.size()), expected_frames) << "not every frame was answered";
  EXPECT_EQ(static_cast<int>(colours.size()), expected_frames);
  EXPECT_EQ(static_cast<int>(confidences.size()), expected_frames);
  const ir_terrain::common::ClassSet& classes = dataset.classes();
  const int class_count = classes.size();
  double error_sum = 0;
  // Per label value over all frames: labelled pixels of the truth, predicted pixels, and the
  // sum of the colour image's pixels where it was predicted.
  std::vector<double> truth_pixels(class_count + 1, 0), predicted_pixels(class_count + 1, 0);
  std::vector<cv::Vec3d> colour_sums(class_count + 1, cv::Vec3d(0, 0, 0));
  for (const auto& [frame, msg] : labels) {
    EXPECT_EQ(msg->header.frame_id, "ir_optical");
    ASSERT_EQ(msg->encoding, "mono8");
    const cv::Mat predicted = cv_bridge::toCvShare(msg)->image;
    const cv::Mat truth = dataset.labels(frame);
    ASSERT_EQ(predicted.size(), truth.size());
    double max_label = 0;
    cv::minMaxLoc(predicted, nullptr, &max_label);
    EXPECT_LE(max_label, class_count);
    error_sum += ir_terrain::offline::evaluation::scoreSegmentation(truth, predicted).error;
    ASSERT_EQ(colours.at(frame)->encoding, "bgr8");
    const cv::Mat colour = cv_bridge::toCvShare(colours.at(frame))->image;
    ASSERT_EQ(colour.size(), predicted.size());
    for (int v = 0; v < predicted.rows; ++v) {
      for (int u = 0; u < predicted.cols; ++u) {
        const int p = std::min<int>(predicted.at<std::uint8_t>(v, u), class_count);
        ++predicted_pixels[p];
        colour_sums[p] += cv::Vec3d(colour.at<cv::Vec3b>(v, u));
        ++truth_pixels[std::min<int>(truth.at<std::uint8_t>(v, u), class_count)];
      }
    }
    EXPECT_EQ(confidences.at(frame)->header.stamp, msg->header.stamp);
    // The labels' pixels are the frame's (telemetry rows cropped): their camera_info is the
    // dataset's camera, lens included.
    const auto info = label_infos.find(std::lround(msg->header.stamp.toSec() * 1000));
    ASSERT_NE(info, label_infos.end()) << "no camera_info for the labels of " << frame;
    const ir_terrain::common::CameraIntrinsics& camera = *dataset.intrinsics();
    EXPECT_EQ(info->second->header.frame_id, msg->header.frame_id);
    EXPECT_EQ(info->second->width, msg->width);
    EXPECT_EQ(info->second->height, msg->height);
    EXPECT_NEAR(info->second->K[0], camera.fx, 1e-6);
    EXPECT_NEAR(info->second->K[2], camera.cx, 1e-6);
    EXPECT_NEAR(info->second->K[5], camera.cy, 1e-6);
    EXPECT_EQ(info->second->D, camera.distortion);
  }
  // Every class the truth holds (1 % of the labelled pixels or more) is predicted somewhere, in
  // its own colour: the overlay tints the grey frame towards the class's colour, so the mean
  // colour of a class's pixels, less its grey part, points towards that colour more than
  // towards any other class's.
  const double labelled = std::accumulate(truth_pixels.begin() + 1, truth_pixels.end(), 0.0);
  const auto chroma = [](const cv::Vec3d& bgr) {
    const double grey = (bgr[0] + bgr[1] + bgr[2]) / 3;
    cv::Vec3d c = bgr - cv::Vec3d(grey, grey, grey);
    const double n = cv::norm(c);
    return n > 0 ? c / n : c;
  };
  for (int label = 1; label <= class_count; ++label) {
    if (truth_pixels[label] < 0.01 * labelled) continue;
    EXPECT_GT(predicted_pixels[label], 0.1 * truth_pixels[label])
        << "class " << classes.name(label) << " (" << label << ") is hardly ever predicted";
    if (predicted_pixels[label] == 0) continue;
    const cv::Vec3d seen = chroma(colour_sums[label] / predicted_pixels[label]);
    int closest = 0;
    double best = -2;
    for (int other = 1; other <= class_count; ++other) {
      const double match = seen.dot(chroma(cv::Vec3d(classes.color(other))));
      if (match > best) {
        best = match;
        closest = other;
      }
    }
    EXPECT_EQ(closest, label) << "the colour of class " << classes.name(label);
  }
  const double mean_error = error_sum / labels.size();
  RecordProperty("mean_error", std::to_string(mean_error));
  std::printf("terrain nodelet: mean per-image error %.4f over %zu frames\n", mean_error,
              labels.size());
  EXPECT_LT(mean_error, max_mean_error)
      << "with the model " << ros::NodeHandle("/terrain").param<std::string>("model", "?")
      << ": if it is a shipped one (config/models/) and the change was meant to move the "
         "results, make the shipped models again with scripts/train_models";

  // The pose: one transform per frame, finite, following the ground truth. Both trajectories
  // are compared relative to their first frame (odom starts where the camera starts).
  const double max_rotation_deg = pnh.param("max_rotation_error_deg", 1.0);
  const double max_step_error = pnh.param("max_step_length_error", 0.3);
  EXPECT_EQ(static_cast<int>(estimated.size()), expected_frames) << "tf missing for some frames";
  ASSERT_GE(estimated.size(), 10u);
  const long first = estimated.begin()->first;
  ASSERT_TRUE(truth_pose.count(first));
  const Eigen::Isometry3d est0 = estimated.at(first), gt0 = truth_pose.at(first);
  double worst_rotation = 0, worst_tilt = 0, path_est = 0, path_gt = 0;
  Eigen::Isometry3d prev_est = est0, prev_gt = gt0;
  // odom is levelled by the ground (the world's z is up): the optical axis's elevation in odom is
  // the true one, though the camera looks 7 deg down.
  auto elevation_deg = [](const Eigen::Isometry3d& pose) {
    return std::asin(std::clamp(pose.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
  };
  for (const auto& [key, est] : estimated) {
    ASSERT_TRUE(est.matrix().allFinite());
    ASSERT_TRUE(truth_pose.count(key)) << "no ground truth at " << key;
    const Eigen::Isometry3d& gt = truth_pose.at(key);
    const Eigen::Matrix3d r_est = (est0.inverse() * est).linear();
    const Eigen::Matrix3d r_gt = (gt0.inverse() * gt).linear();
    worst_rotation = std::max(worst_rotation,
                              Eigen::AngleAxisd(r_est.transpose() * r_gt).angle() * 180.0 / M_PI);
    worst_tilt = std::max(worst_tilt, std::abs(elevation_deg(est) - elevation_deg(gt)));
    path_est += (est.translation() - prev_est.translation()).norm();
    path_gt += (gt.translation() - prev_gt.translation()).norm();
    prev_est = est;
    prev_gt = gt;
  }
  // Features and status: one of each per frame, consistent with each other; tracking runs.
  EXPECT_EQ(static_cast<int>(features.size()), expected_frames);
  EXPECT_EQ(static_cast<int>(statuses.size()), expected_frames);
  int tracking_frames = 0, frozen_frames = 0;
  const int expected_frozen = pnh.param("expected_frozen", 0);
  for (const auto& [key, status] : statuses) {
    ASSERT_TRUE(features.count(key)) << "status without features at " << key;
    const auto& f = *features.at(key);
    EXPECT_EQ(f.features.size(), status->features);
    ASSERT_EQ(f.class_names, classes.names());
    if (!f.features.empty()) {
      EXPECT_EQ(f.features.front().membership.size(), classes.names().size());
    }
    EXPECT_LE(status->tracked, status->features);
    EXPECT_GT(status->total_ms, 0.0f);
    tracking_frames += status->tracking_state == "tracking";
    frozen_frames += status->tracking_state == "frozen";
    // A freeze or anything else in the bag never loses the track or resets it.
    EXPECT_NE(status->tracking_state, "lost") << "at " << key << ": " << status->failure;
    EXPECT_NE(status->tracking_state, "reset") << "at " << key << ": " << status->failure;
  }
  EXPECT_EQ(frozen_frames, expected_frozen);
  EXPECT_GE(tracking_frames, expected_frames - 2 - expected_frozen);
  // Frozen frames (flat-field correction) repeat the labels of the frame before: no flicker.
  const sensor_msgs::Image* previous_labels = nullptr;
  for (const auto& [frame, msg] : labels) {
    const auto status = statuses.find(std::lround(msg->header.stamp.toSec() * 1000));
    if (previous_labels && status != statuses.end() && status->second->tracking_state == "frozen") {
      EXPECT_TRUE(msg->data == previous_labels->data) << "labels of frozen frame " << frame;
    }
    previous_labels = msg.get();
  }
  RecordProperty("worst_rotation_error_deg", std::to_string(worst_rotation));
  RecordProperty("path_length_m", std::to_string(path_est) + " vs " + std::to_string(path_gt));
  RecordProperty("worst_tilt_error_deg", std::to_string(worst_tilt));
  std::printf(
      "terrain nodelet: worst rotation error %.3f deg, tilt in odom %.3f deg, path %.3f m "
      "(truth %.3f m)\n",
      worst_rotation, worst_tilt, path_est, path_gt);
  EXPECT_LT(worst_rotation, max_rotation_deg);
  EXPECT_LT(worst_tilt, max_rotation_deg) << "odom is not level";
  EXPECT_NEAR(path_est, path_gt, max_step_error * path_gt);
}

}  // namespace
