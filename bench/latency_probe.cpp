// ir_terrain_latency_probe: end-to-end latency of the terrain nodelet, from the image stamp to
// the labels arriving here. Publishes the frames of a dataset folder live (stamp = now) with
// their camera_info at a fixed rate on /ir/image_raw, and times each /labels answer.
//   rosrun ir_terrain ir_terrain_latency_probe _dataset:=DIR [_rate:=30] [_frames:=600]
//   (bench/latency.launch starts the nodelet and this probe)
// Prints the median, 90th and 99th percentiles and the maximum, in milliseconds, and how many
// frames were not answered.
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>
#include <vector>

#include <cv_bridge/cv_bridge.h>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "ir_terrain_latency_probe");
  ros::NodeHandle nh, pnh("~");
  const std::string dir = pnh.param<std::string>("dataset", "");
  const double rate = pnh.param("rate", 30.0);
  const int frames = pnh.param("frames", 600);
  std::vector<sensor_msgs::ImagePtr> images;
  sensor_msgs::CameraInfo info;
  try {
    const ir_terrain::offline::dataset::Dataset dataset =
        ir_terrain::offline::dataset::Dataset::open(dir);
    for (const std::string& name : dataset.frames()) {
      images.push_back(
          cv_bridge::CvImage(std_msgs::Header(), "mono8", dataset.image(name)).toImageMsg());
      if (images.size() >= 240) break;
    }
    if (!dataset.intrinsics()) throw ir_terrain::common::InvalidInput("no camera.yaml");
    const ir_terrain::common::CameraIntrinsics& k = *dataset.intrinsics();
    info.width = k.width;
    info.height = k.height;
    info.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  } catch (const ir_terrain::common::Error& e) {
    std::fprintf(stderr, "ir_terrain_latency_probe: ~dataset '%s': %s\n", dir.c_str(), e.what());
    return 1;
  }
  ros::Publisher image_pub = nh.advertise<sensor_msgs::Image>("/ir/image_raw", 5);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/ir/camera_info", 5);
  std::mutex mutex;
  std::map<ros::Time, double> latency_ms;
  ros::Subscriber labels =
      nh.subscribe<sensor_msgs::Image>("/labels", 100, [&](const sensor_msgs::ImageConstPtr& m) {
        const double ms = (ros::Time::now() - m->header.stamp).toSec() * 1000.0;
        std::lock_guard<std::mutex> lock(mutex);
        latency_ms[m->header.stamp] = ms;
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();
  while (ros::ok() && (image_pub.getNumSubscribers() == 0 || labels.getNumPublishers() == 0)) {
    ros::WallDuration(0.1).sleep();
  }
  ros::WallDuration(2.0).sleep();  // the nodelet's model is loaded, its subscriptions settled
  ros::Rate loop(rate);
  std::vector<ros::Time> sent;
  for (int i = 0; i < frames && ros::ok(); ++i) {
    const ros::Time now = ros::Time::now();
    images[i % images.size()]->header.stamp = info.header.stamp = now;
    images[i % images.size()]->header.frame_id = info.header.frame_id = "ir_optical";
    image_pub.publish(images[i % images.size()]);
    info_pub.publish(info);
    sent.push_back(now);
    loop.sleep();
  }
  ros::WallDuration(1.0).sleep();
  spinner.stop();
  std::vector<double> ms;
  for (const auto& [stamp, value] : latency_ms) ms.push_back(value);
  if (ms.empty()) {
    std::fprintf(stderr, "ir_terrain_latency_probe: no labels came back\n");
    return 1;
  }
  std::sort(ms.begin(), ms.end());
  auto percentile = [&](double p) { return ms[std::min(ms.size() - 1, size_t(p * ms.size()))]; };
  std::printf(
      "latency, image stamp to labels received, %zu of %zu frames at %.0f Hz: median %.2f ms, "
      "p90 %.2f ms, p99 %.2f ms, max %.2f ms (%zu not answered)\n",
      ms.size(), sent.size(), rate, percentile(0.5), percentile(0.9), percentile(0.99), ms.back(),
      sent.size() - ms.size());
  return 0;
}
