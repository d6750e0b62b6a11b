// ir_terrain_bag_montage: a picture of a few frames of an image topic in a bag, e.g. the
// colour overlays that the nodelet published during a replay (scripts/demo).
//   ir_terrain_bag_montage BAG TOPIC OUT.png [COUNT]
#include <cstdio>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: ir_terrain_bag_montage BAG TOPIC OUT.png [COUNT]\n");
    return 2;
  }
  const std::string bag_path = argv[1], topic = argv[2], out = argv[3];
  const int count = argc > 4 ? std::max(1, std::atoi(argv[4])) : 6;
  std::vector<sensor_msgs::ImageConstPtr> frames;
  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
      if (auto image = m.instantiate<sensor_msgs::Image>()) frames.push_back(image);
    }
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "ir_terrain_bag_montage: %s: %s\n", bag_path.c_str(), e.what());
    return 1;
  }
  if (frames.empty()) {
    std::fprintf(stderr, "ir_terrain_bag_montage: no sensor_msgs/Image on %s in %s\n",
                 topic.c_str(), bag_path.c_str());
    return 1;
  }
  const int n = std::min<int>(count, static_cast<int>(frames.size()));
  const int columns = n < 3 ? n : 3;
  const int rows = (n + columns - 1) / columns;
  const int tile_w = 426,
            tile_h = static_cast<int>(tile_w * double(frames[0]->height) / frames[0]->width);
  cv::Mat sheet(rows * (tile_h + 22), columns * tile_w, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int i = 0; i < n; ++i) {
    const auto& msg = frames[static_cast<size_t>(i) * frames.size() / n];
    cv::Mat bgr;
    try {
      bgr = cv_bridge::toCvCopy(msg, "bgr8")->image;
    } catch (const cv_bridge::Exception& e) {
      std::fprintf(stderr, "ir_terrain_bag_montage: cannot convert %s to bgr8: %s\n",
                   msg->encoding.c_str(), e.what());
      return 1;
    }
    cv::Mat tile;
    cv::resize(bgr, tile, {tile_w, tile_h}, 0, 0, cv::INTER_AREA);
    const int x = (i % columns) * tile_w, y = (i / columns) * (tile_h + 22);
    tile.copyTo(sheet(cv::Rect(x, y + 22, tile_w, tile_h)));
    char caption[64];
    std::snprintf(caption, sizeof(caption), "%s  t = %.2f s", topic.c_str(),
                  (msg->header.stamp - frames.front()->header.stamp).toSec());
    cv::putText(sheet, caption, {x + 6, y + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(out, sheet)) {
    std::fprintf(stderr, "ir_terrain_bag_montage: cannot write %s\n", out.c_str());
    return 1;
  }
  std::printf("ir_terrain_bag_montage: %d of %zu frames of %s -> %s\n", n, frames.size(),
              topic.c_str(), out.c_str());
  return 0;
}
