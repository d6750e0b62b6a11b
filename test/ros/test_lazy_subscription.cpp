// The nodelet subscribes to the camera only while an output has a subscriber (image_proc's
// lazy subscription), and answers frames while it does; dynamic_reconfigure changes a
// parameter and the next frames follow it.
//
// Neither test can pass without a live nodelet: each first waits for the nodelet to be loaded
// (its services answer, the manager advertises its outputs), and the reconfigure test checks
// that the manager process is the same and the nodelet still answers frames, and follows a
// second reconfiguration, after the call.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <dynamic_reconfigure/Reconfigure.h>

#include <atomic>
#include <mutex>

#include "ir_terrain/TerrainStatus.h"
#include "node_process.h"
#include "wait_for.h"

namespace {

using ir_terrain::test::holdsFor;
using ir_terrain::test::pidOfNode;
using ir_terrain::test::registeredNodes;
using ir_terrain::test::serviceAnswers;
using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

const std::string kManager = "/manager";
const std::string kNodelet = "/terrain";
const std::string kCamera = "/cam/image_raw";

// The nodelet is loaded and up: its services answer and the manager advertises its outputs.
testing::AssertionResult nodeletUp() {
  return waitForNodelet(kManager, kNodelet, {"/labels", "/status", "/features"},
                        {kNodelet + "/reload_model"}, 20.0);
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
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kCamera, 5);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/cam/camera_info", 5);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  ASSERT_TRUE(nodeletUp());
  // Nobody listens to it yet: it must not subscribe. The nodelet subscribes (when it does) in
  // onInit right after advertising reload_model; the master has its registration at once, our
  // publisher a connection soon after. Watched for a second (a thing that must not happen).
  EXPECT_TRUE(holdsFor(
      [&] { return image_pub.getNumSubscribers() == 0 && registeredNodes(kCamera, false).empty(); },
      1.0, "no subscriber on " + kCamera + " while nobody listens to the nodelet"));
  EXPECT_EQ(image_pub.getNumSubscribers(), 0u) << "subscribed although nobody listens";

  std::atomic<int> answered{0};
  ros::Subscriber labels = nh.subscribe<sensor_msgs::Image>(
      "/labels", 10, [&](const sensor_msgs::ImageConstPtr&) { ++answered; });
  ASSERT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() > 0; }, 15.0,
                      "a subscriber on " + kCamera + " once /labels has one"))
      << "did not subscribe when /labels got a subscriber";
  ASSERT_TRUE(waitFor([&] { return info_pub.getNumSubscribers() > 0; }, 5.0,
                      "a subscriber on /cam/camera_info"));
  ASSERT_TRUE(waitFor([&] { return labels.getNumPublishers() > 0; }, 5.0,
                      "our /labels subscriber connected to the nodelet"));
  // Frames at about 3 Hz (a pacing of publications, not a wait) until three are answered.
  for (unsigned seq = 0; seq < 10 && answered < 3; ++seq) {
    const sensor_msgs::Image image = frame(seq);
    image_pub.publish(image);
    info_pub.publish(info(image));
    ros::WallDuration(0.3).sleep();
  }
  EXPECT_TRUE(waitFor([&] { return answered >= 3; }, 10.0, "three frames answered on /labels"))
      << "frames were not answered";

  labels.shutdown();
  EXPECT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() == 0; }, 15.0,
                      "no subscriber on " + kCamera + " after the last listener left"))
      << "still subscribed after the last listener left";
  spinner.stop();
}

TEST(Reconfigure, TheNextFramesFollowANewThreshold) {
  ros::NodeHandle nh;
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>(kCamera, 5);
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
  ASSERT_TRUE(nodeletUp());
  const int manager_pid = pidOfNode(kManager);
  ASSERT_GT(manager_pid, 0) << "no process of the nodelet manager " << kManager;
  ASSERT_TRUE(waitFor([&] { return image_pub.getNumSubscribers() > 0; }, 15.0,
                      "a subscriber on " + kCamera + " once /status has one"));
  ASSERT_TRUE(waitFor([&] { return info_pub.getNumSubscribers() > 0; }, 5.0,
                      "a subscriber on /cam/camera_info"));
  ASSERT_TRUE(waitFor([&] { return status.getNumPublishers() > 0; }, 5.0,
                      "our /status subscriber connected to the nodelet"));
  // The features of three frames, sent at about 3 Hz (a pacing of publications, not a wait):
  // fails unless all three are answered.
  auto featuresOfNextFrames = [&](unsigned first_seq, const std::string& when) {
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
    EXPECT_TRUE(waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return counts.size() >= 3;
        },
        5.0, "the statuses of three frames " + when))
        << "the nodelet did not answer " << when;
    std::lock_guard<std::mutex> lock(mutex);
    return std::make_pair(counts.size(), counts.empty() ? 0u : counts.back());
  };
  const auto [answered_before, before] = featuresOfNextFrames(100, "before the reconfiguration");
  ASSERT_EQ(answered_before, 3u);
  ASSERT_GT(before, 20u);

  double default_threshold = 0;
  ASSERT_TRUE(nh.getParam(kNodelet + "/hessian_threshold", default_threshold));
  auto reconfigure = [&](double value) {
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::DoubleParameter threshold;
    threshold.name = "hessian_threshold";
    threshold.value = value;
    srv.request.config.doubles.push_back(threshold);
    EXPECT_TRUE(ros::service::call(kNodelet + "/set_parameters", srv))
        << "the call of " << kNodelet << "/set_parameters failed";
    for (const auto& p : srv.response.config.doubles) {
      if (p.name == "hessian_threshold") return p.value;
    }
    return -1.0;
  };
  const double set = reconfigure(0.009);  // far above this texture's responses
  ASSERT_FALSE(HasFailure());
  EXPECT_DOUBLE_EQ(set, 0.009) << "the configuration the nodelet answered with";
  const auto [answered_after, after] = featuresOfNextFrames(200, "after the reconfiguration");
  // Still alive: the same manager process, its service answering, every frame answered.
  EXPECT_EQ(pidOfNode(kManager), manager_pid) << "the nodelet manager died or restarted";
  EXPECT_TRUE(serviceAnswers(kNodelet + "/set_parameters")) << "the nodelet is gone";
  ASSERT_EQ(answered_after, 3u) << "the nodelet stopped answering after the reconfiguration";
  EXPECT_LT(after, before / 4) << "features " << before << " -> " << after;

  // And it follows the next reconfiguration: the default threshold gives the features back.
  EXPECT_DOUBLE_EQ(reconfigure(default_threshold), default_threshold);
  const auto [answered_restored, restored] = featuresOfNextFrames(300, "after the restoration");
  ASSERT_EQ(answered_restored, 3u);
  EXPECT_EQ(restored, before) << "features " << before << " -> " << after << " -> " << restored
                              << " (threshold " << default_threshold << " -> 0.009 -> "
                              << default_threshold << ")";
  spinner.stop();
}

}  // namespace
