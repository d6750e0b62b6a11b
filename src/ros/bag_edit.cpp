// ir_terrain_bag_edit: a copy of a camera bag with the faults that real IR recordings have, to
// test the nodelet against them (see README, "Test bags"):
//   ir_terrain_bag_edit --in BAG --out BAG [--freeze FIRST:COUNT]... [--compress png|jpeg]
//                       [--jpeg-quality Q] [--drop P] [--seed S] [--repeat N]
// --freeze FIRST:COUNT  image frames FIRST .. FIRST+COUNT-1 (0-based) repeat the pixels of frame
//                       FIRST-1, stamps unchanged: a thermal camera's flat-field correction
// --compress CODEC      every sensor_msgs/Image on T becomes a sensor_msgs/CompressedImage on
//                       T/compressed, as image_transport's compressed plugin writes it
// --drop P              each image frame is left out with probability P (camera_info kept)
// --repeat N            the bag N times in a row, each copy shifted in time to follow the last
//                       (stamps keep increasing; the scene starts again): a long drive to soak
// Everything else (camera_info, tf) is copied as it is.
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/ros/image_conversion.h"

namespace {

struct Options {
  std::string in, out, codec;
  int jpeg_quality = 90;
  double drop = 0;
  unsigned seed = 1;
  int repeat = 1;
  std::map<int, int> freeze;  // first frame -> count
};

[[noreturn]] void usage(const std::string& problem) {
  std::fprintf(stderr,
               "ir_terrain_bag_edit: %s\n"
               "usage: ir_terrain_bag_edit --in BAG --out BAG [--freeze FIRST:COUNT]... "
               "[--compress png|jpeg] [--jpeg-quality Q] [--drop P] [--seed S] [--repeat N]\n",
               problem.c_str());
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage(flag + " needs a value");
    const std::string value = argv[++i];
    try {
      if (flag == "--in") {
        o.in = value;
      } else if (flag == "--out") {
        o.out = value;
      } else if (flag == "--compress") {
        if (value != "png" && value != "jpeg") usage("--compress " + value + ": png or jpeg");
        o.codec = value;
      } else if (flag == "--jpeg-quality") {
        o.jpeg_quality = std::stoi(value);
      } else if (flag == "--drop") {
        o.drop = std::stod(value);
        if (!(o.drop >= 0 && o.drop < 1)) usage("--drop " + value + ": must be in [0, 1)");
      } else if (flag == "--repeat") {
        o.repeat = std::stoi(value);
        if (o.repeat < 1) usage("--repeat " + value + ": must be >= 1");
      } else if (flag == "--seed") {
        o.seed = static_cast<unsigned>(std::stoul(value));
      } else if (flag == "--freeze") {
        const size_t colon = value.find(':');
        if (colon == std::string::npos) usage("--freeze " + value + ": expected FIRST:COUNT");
        const int first = std::stoi(value.substr(0, colon)),
                  count = std::stoi(value.substr(colon + 1));
        if (first < 1 || count < 1) usage("--freeze " + value + ": FIRST >= 1 and COUNT >= 1");
        o.freeze[first] = count;
      } else {
        usage("unknown option " + flag);
      }
    } catch (const std::logic_error&) {
      usage(flag + " " + value + ": not a number");
    }
  }
  if (o.in.empty() || o.out.empty()) usage("--in and --out are required");
  return o;
}

bool frozen(const Options& o, int frame) {
  for (const auto& [first, count] : o.freeze) {
    if (frame >= first && frame < first + count) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int frames = 0, written = 0, dropped = 0, held = 0;
  try {
    rosbag::Bag in(o.in, rosbag::bagmode::Read), out(o.out, rosbag::bagmode::Write);
    rosbag::View all(in);
    if (all.size() == 0) throw rosbag::BagException("the bag is empty");
    // A copy starts one mean frame interval after the last one ends.
    size_t images = 0;
    for (const rosbag::MessageInstance& m : all) images += m.isType<sensor_msgs::Image>();
    const ros::Duration length = all.getEndTime() - all.getBeginTime();
    const ros::Duration period =
        length + ros::Duration(length.toSec() / std::max<size_t>(1, images - 1));
    sensor_msgs::ImageConstPtr last_shown;  // the frame a freeze repeats
    for (int copy = 0; copy < o.repeat; ++copy) {
      const ros::Duration shift = period * copy;
      for (const rosbag::MessageInstance& m : all) {
        const ros::Time time = m.getTime() + shift;
        const sensor_msgs::ImageConstPtr image = m.instantiate<sensor_msgs::Image>();
        if (!image) {
          if (copy == 0) {
            out.write(m.getTopic(), time, m, m.getConnectionHeader());
          } else if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
            if (m.getTopic() == "/tf_static") continue;  // latched once is enough
            tf2_msgs::TFMessage shifted = *tf;
            for (auto& t : shifted.transforms) t.header.stamp += shift;
            out.write(m.getTopic(), time, shifted);
          } else if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
            sensor_msgs::CameraInfo shifted = *info;
            shifted.header.stamp += shift;
            out.write(m.getTopic(), time, shifted);
          } else {
            out.write(m.getTopic(), time, m, m.getConnectionHeader());
          }
          continue;
        }
        const int frame = frames++;
        sensor_msgs::Image edited = *image;
        edited.header.stamp += shift;
        if (frozen(o, frame) && last_shown) {
          edited.data = last_shown->data;
          ++held;
        } else {
          last_shown = image;
        }
        if (o.drop > 0 && uniform(rng) < o.drop) {
          ++dropped;
          continue;
        }
        if (o.codec.empty()) {
          out.write(m.getTopic(), time, edited);
        } else {
          out.write(m.getTopic() + "/compressed", time,
                    ir_terrain::ros_io::encodeCompressedImage(edited, o.codec, o.jpeg_quality));
        }
        ++written;
      }
    }
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "ir_terrain_bag_edit: %s\n", e.what());
    return 1;
  } catch (const ir_terrain::common::Error& e) {
    std::fprintf(stderr, "ir_terrain_bag_edit: %s\n", e.what());
    return 1;
  }
  if (frames == 0) {
    std::fprintf(stderr, "ir_terrain_bag_edit: no sensor_msgs/Image in %s\n", o.in.c_str());
    return 1;
  }
  std::printf("ir_terrain_bag_edit: %d image frames: %d written%s%s, %d frozen, %d dropped -> %s\n",
              frames, written, o.codec.empty() ? "" : " as ", o.codec.c_str(), held, dropped,
              o.out.c_str());
  return 0;
}
