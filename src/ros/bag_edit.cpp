// ir_terrain_bag_edit: a copy of a camera bag with the faults that real IR recordings have, to
// test the nodelet against them (see README, "Test bags"):
//   ir_terrain_bag_edit --in BAG --out BAG [--freeze FIRST:COUNT]... [--compress png|jpeg]
//                       [--jpeg-quality Q] [--drop P] [--seed S] [--repeat N]
//                       [--encoding bgr8] [--telemetry-rows N]
// --freeze FIRST:COUNT  image frames FIRST .. FIRST+COUNT-1 (0-based) repeat the pixels of frame
//                       FIRST-1, stamps unchanged: a thermal camera's flat-field correction
// --compress CODEC      every sensor_msgs/Image on T becomes a sensor_msgs/CompressedImage on
//                       T/compressed, as image_transport's compressed plugin writes it
// --drop P              each image frame is left out with probability P (camera_info kept)
// --repeat N            the bag N times in a row, each copy shifted in time to follow the last
//                       (stamps keep increasing; the scene starts again): a long drive to soak
// --encoding bgr8       mono8 images as bgr8, the grey in all three channels: what thermal
//                       drivers publish in their AGC (8-bit video) mode
// --telemetry-rows N    N rows of telemetry above every image (a Boson's 640x514 raw frames),
//                       camera_info grown to match (height + N, the principal point N lower)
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

#include <opencv2/imgproc.hpp>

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
  std::string encoding;
  int telemetry_rows = 0;
};

[[noreturn]] void usage(const std::string& problem) {
  std::fprintf(stderr,
               "ir_terrain_bag_edit: %s\n"
               "usage: ir_terrain_bag_edit --in BAG --out BAG [--freeze FIRST:COUNT]... "
               "[--compress png|jpeg] [--jpeg-quality Q] [--drop P] [--seed S] [--repeat N] "
               "[--encoding bgr8] [--telemetry-rows N]\n",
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
      } else if (flag == "--encoding") {
        if (value != "bgr8") usage("--encoding " + value + ": bgr8");
        o.encoding = value;
      } else if (flag == "--telemetry-rows") {
        o.telemetry_rows = std::stoi(value);
        if (o.telemetry_rows < 1 || o.telemetry_rows > 16)
          usage("--telemetry-rows " + value + ": must be in [1, 16]");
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

// The frame as a camera with the options' encoding and telemetry rows would send it.
void reshape(const Options& o, int frame, sensor_msgs::Image& image) {
  if (o.telemetry_rows > 0) {
    // Telemetry rows hold counters and status words, nothing like the scene: the frame
    // number and a ramp, so that they would disturb features and gain if they were kept.
    std::vector<std::uint8_t> rows(static_cast<size_t>(image.step) * o.telemetry_rows);
    for (size_t i = 0; i < rows.size(); ++i) {
      rows[i] = static_cast<std::uint8_t>(i % 7 == 0 ? frame : (i * 37) & 0xff);
    }
    image.data.insert(image.data.begin(), rows.begin(), rows.end());
    image.height += o.telemetry_rows;
  }
  if (o.encoding == "bgr8") {
    if (image.encoding != "mono8") {
      throw ir_terrain::common::InvalidInput("--encoding bgr8 takes mono8 images, not " +
                                             image.encoding);
    }
    const cv::Mat mono = ir_terrain::ros_io::imageView(image);
    cv::Mat bgr;
    cv::cvtColor(mono, bgr, cv::COLOR_GRAY2BGR);
    image.encoding = "bgr8";
    image.step = image.width * 3;
    image.data.assign(bgr.data, bgr.data + bgr.total() * bgr.elemSize());
  }
}

void reshape(const Options& o, sensor_msgs::CameraInfo& info) {
  if (o.telemetry_rows == 0) return;
  info.height += o.telemetry_rows;
  info.K[5] += o.telemetry_rows;
  info.P[6] += o.telemetry_rows;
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
          if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
            sensor_msgs::CameraInfo edited_info = *info;
            edited_info.header.stamp += shift;
            reshape(o, edited_info);
            out.write(m.getTopic(), time, edited_info);
          } else if (copy == 0) {
            out.write(m.getTopic(), time, m, m.getConnectionHeader());
          } else if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
            if (m.getTopic() == "/tf_static") continue;  // latched once is enough
            tf2_msgs::TFMessage shifted = *tf;
            for (auto& t : shifted.transforms) t.header.stamp += shift;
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
        reshape(o, frame, edited);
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
