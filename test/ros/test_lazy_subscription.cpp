// The nodelet subscribes to the camera only while an output has a subscriber (image_proc's
// lazy subscription), and answers frames while it does; dynamic_reconfigure changes a
// parameter and the next frames follow it.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <dynamic_reconfigure/Reconfigure.h>

#include <atomic>
#include <mutex>

#include "ir_terrain/TerrainStatus.h"

namespace {

bool waitFor(const std::function<bool()>& condition, double seconds) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(seconds);
  while (ros::WallTime::now() < deadline) {
    if (condition()) return true;
    ros::WallDuration(0.05).sleep();
  }
  return condition();
}

sensor_msgs::Image frame(unsigned seq) {
  sensor_msgs::Image image;
  image.header.seq = seq;
  image.header.stamp = ros::Time(1000.0 + seq / 30.0);
  image.header.frame_id = "cam";
  image.width = 160;
  image.height = 128;
  image.encoding = sensor_msgs::image_encodings::MONO8;
  image.step = image.width;
  image.data.resize(image.step * image.height);
  for (size_t i = 0; i < image.data.size(); ++i) {
    image.data[i] = static_cast<std::uint8_t>((i * 2654435761u) >> 24);  // texture
  }
  return image;
}

sensor_msgs::CameraInfo info(const sensor_msgs::Image& image) {
  sensor_msgs::CameraInfo ci;
  ci.header = image.header;
  ci.width = image.width;
  ci.height = image.height;
  ci.K = {170, 0, 79.5, 0, 170, 63.5, 0, 0, 1};
  return ci;
}

TEST(LazySubscription, SubscribesOnlyWhileSomeoneListens) {
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>("/cam/image_raw", 5);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/cam/camera_info", 5);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  // Give the nodelet time to come up; nobody listens to it yet.
  ros::WallDuration(3.0).sleep();
  EXPECT_EQ(image_pub.getNumSubscribers(), 0u) << "subscribed although nobody listens";

  std::atomic<int> answered{0};
  ros::Subscriber labels = nh.subscribe<sensor_msgs::Image>(
      "/labels", 10, [&](const sensor_msgs::ImageConstPtr&) { ++answered; });
  ASSERT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() > 0; }, 15.0))
      << "did not subscribe when /labels got a subscriber";
  ASSERT_TRUE(waitFor([&] { return info_pub.getNumSubscribers() > 0; }, 5.0));
  for (unsigned seq = 0; seq < 10 && answered < 3; ++seq) {
    const sensor_msgs::Image image = frame(seq);
    image_pub.publish(image);
    info_pub.publish(info(image));
    ros::WallDuration(0.3).sleep();
  }
  EXPECT_TRUE(waitFor([&] { return answered >= 3; }, 10.0)) << "frames were not answered";

  labels.shutdown();
  EXPECT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() == 0; }, 15.0))
      << "still subscribed after the last listener left";
  spinner.stop();
}

TEST(Reconfigure, TheNextFramesFollowANewThreshold) {
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>("/cam/image_raw", 5);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/cam/camera_info", 5);
  std::mutex mutex;
  std::vector<unsigned> counts;
  ros::Subscriber status = nh.subscribe<ir_terrain::TerrainStatus>(
      "/status", 10, [&](const ir_terrain::TerrainStatusConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        counts.push_back(m->features);
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  ASSERT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() > 0; }, 15.0));
  auto featuresOfNextFrames = [&](unsigned first_seq) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      counts.clear();
    }
    for (unsigned seq = first_seq; seq < first_seq + 3; ++seq) {
      const sensor_msgs::Image image = frame(seq);
      image_pub.publish(image);
      info_pub.publish(info(image));
      ros::WallDuration(0.3).sleep();
    }
    waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return counts.size() >= 3;
        },
        5.0);
    std::lock_guard<std::mutex> lock(mutex);
    return counts.empty() ? 0u : counts.back();
  };
  const unsigned before = featuresOfNextFrames(100);
  ASSERT_GT(before, 20u);

  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter threshold;
  threshold.name = "hessian_threshold";
  threshold.value = 0.009;  // far above this texture's responses
  srv.request.config.doubles.push_back(threshold);
  ASSERT_TRUE(ros::service::call("/terrain/set_parameters", srv));
  const unsigned after = featuresOfNextFrames(200);
  EXPECT_LT(after, before / 4) << "features " << before << " -> " << after;
  spinner.stop();
}

}  // namespace
