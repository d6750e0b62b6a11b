// Checks what the terrain nodelet publishes for the simulated drive: one label image per input
// frame with the input's header, valid label values, and labels close to the ground truth of
// the dataset the bag was rendered with.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include <cmath>
#include <map>
#include <mutex>

#include <cv_bridge/cv_bridge.h>

#include "ir_terrain/dataset/dataset.h"
#include "ir_terrain/evaluation/segmentation_evaluation.h"

namespace {

TEST(TerrainNodelet, PublishesLabelsCloseToTheGroundTruthForEveryFrame) {
  ros::NodeHandle nh, pnh("~");
  const std::string dataset_dir = pnh.param<std::string>("dataset", "");
  const int expected_frames = pnh.param("expected_frames", 60);
  const double max_mean_error = pnh.param("max_mean_error", 0.35);
  const ir_terrain::Dataset dataset = ir_terrain::Dataset::open(dataset_dir);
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
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(100.0);
  while (ros::WallTime::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (static_cast<int>(labels.size()) >= expected_frames &&
          static_cast<int>(colours.size()) >= expected_frames &&
          static_cast<int>(confidences.size()) >= expected_frames) {
        break;
      }
    }
    ros::WallDuration(0.1).sleep();
  }
  spinner.stop();

  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(labels.count("unknown stamp"), 0u) << "a label image with a stamp of no input frame";
  ASSERT_EQ(static_cast<int>(labels.size()), expected_frames) << "not every frame was answered";
  EXPECT_EQ(static_cast<int>(colours.size()), expected_frames);
  EXPECT_EQ(static_cast<int>(confidences.size()), expected_frames);
  double error_sum = 0;
  for (const auto& [frame, msg] : labels) {
    EXPECT_EQ(msg->header.frame_id, "ir_optical");
    ASSERT_EQ(msg->encoding, "mono8");
    const cv::Mat predicted = cv_bridge::toCvShare(msg)->image;
    const cv::Mat truth = dataset.labels(frame);
    ASSERT_EQ(predicted.size(), truth.size());
    double max_label = 0;
    cv::minMaxLoc(predicted, nullptr, &max_label);
    EXPECT_LE(max_label, 3.0);
    error_sum += ir_terrain::scoreSegmentation(truth, predicted).error;
    EXPECT_EQ(colours.at(frame)->encoding, "bgr8");
    EXPECT_EQ(confidences.at(frame)->header.stamp, msg->header.stamp);
  }
  const double mean_error = error_sum / labels.size();
  RecordProperty("mean_error", std::to_string(mean_error));
  std::printf("terrain nodelet: mean per-image error %.4f over %zu frames\n", mean_error,
              labels.size());
  EXPECT_LT(mean_error, max_mean_error);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_terrain_nodelet");
  const int result = RUN_ALL_TESTS();
  ros::shutdown();
  return result;
}
