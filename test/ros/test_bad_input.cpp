// The bad-input corpus against the real nodelet: every image encoding ROS defines that the
// nodelet does not take, a false-colour palette and a yuv422 frame (taken, by luminance), empty,
// 1x1, odd-sized and larger-than-4K images, width and step that disagree, short data, big-endian
// 16-bit data, camera_info with zeros, NaNs or another size, images without camera_info, stamps of
// zero and going backwards. For each: the error the nodelet logs names the problem, and the good
// frame sent right after it is answered.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include <dynamic_reconfigure/Reconfigure.h>
#include <std_srvs/Trigger.h>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../ros_io/grey_uyvy.h"
#include "ir_terrain/ros/image_conversion.h"
#include "wait_for.h"

namespace {

using ir_terrain::test::waitFor;
using ir_terrain::test::waitForNodelet;

namespace enc = sensor_msgs::image_encodings;

class BadInput : public testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle pnh("~");
    good_ = cv::imread(pnh.param<std::string>("good_image", ""), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(good_.empty()) << "~good_image";
    // How long a frame may take to be answered: the sanitizer build, many times slower, sets more.
    answer_timeout_ = pnh.param("answer_timeout", 10.0);
    image_pub_ = nh_.advertise<sensor_msgs::Image>("/ir/image_raw", 10);
    info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("/ir/camera_info", 10);
    labels_sub_ = nh_.subscribe<sensor_msgs::Image>("/labels", 50,
                                                    [this](const sensor_msgs::ImageConstPtr& m) {
                                                      std::lock_guard<std::mutex> lock(mutex_);
                                                      labelled_.insert(m->header.stamp);
                                                    });
    rosout_sub_ = nh_.subscribe<rosgraph_msgs::Log>(
        "/rosout", 500, [this](const rosgraph_msgs::LogConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          if (m->msg.find("ir_terrain") != std::string::npos) log_.push_back(m->msg);
        });
    spinner_.start();
    ASSERT_TRUE(
        waitForNodelet("/manager", "/terrain", {"/labels"}, {"/terrain/reload_model"}, 30.0));
    ASSERT_TRUE(waitFor(
        [this] {
          return image_pub_.getNumSubscribers() > 0 && info_pub_.getNumSubscribers() > 0 &&
                 labels_sub_.getNumPublishers() > 0;
        },
        30.0, "the nodelet subscribed to /ir/image_raw and /ir/camera_info, and /labels to it"));
    ASSERT_GT(image_pub_.getNumSubscribers(), 0u) << "the nodelet never subscribed";
  }

  sensor_msgs::CameraInfo infoFor(int width, int height) const {
    sensor_msgs::CameraInfo info;
    info.width = width;
    info.height = height;
    const double f = 0.9 * width;
    info.K = {f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1};
    return info;
  }
  sensor_msgs::Image goodImage() const {
    return *cv_bridge::CvImage(std_msgs::Header(), enc::MONO8, good_).toImageMsg();
  }

  void send(sensor_msgs::Image image, sensor_msgs::CameraInfo info, const ros::Time& stamp,
            bool with_info = true) {
    image.header.stamp = info.header.stamp = stamp;
    image.header.frame_id = info.header.frame_id = "ir_optical";
    image_pub_.publish(image);
    if (with_info) info_pub_.publish(info);
  }
  testing::AssertionResult waitForLabels(const ros::Time& stamp, double seconds = 0.0) {
    return waitFor([&] { return labelled(stamp); }, std::max(seconds, answer_timeout_),
                   "the labels of the frame stamped " + std::to_string(stamp.toSec()));
  }
  bool hasLogLine(const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& line : log_) {
      if (line.find(text) != std::string::npos) return true;
    }
    return false;
  }
  testing::AssertionResult waitForLog(const std::string& text, double seconds = 5.0) {
    testing::AssertionResult found =
        waitFor([&] { return hasLogLine(text); }, seconds, "a log line with '" + text + "'");
    if (!found) {
      std::lock_guard<std::mutex> lock(mutex_);
      found << "; the last of " << log_.size() << " lines:";
      for (size_t i = log_.size() > 5 ? log_.size() - 5 : 0; i < log_.size(); ++i) {
        found << "\n  " << log_[i];
      }
    }
    return found;
  }
  bool labelled(const ros::Time& stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    return labelled_.count(stamp) > 0;
  }

  // Sends a bad frame, then a good one; checks the error names the problem, whether the bad
  // frame itself was labelled, and that the good one after it was.
  void check(const std::string& name, const sensor_msgs::Image& bad,
             const sensor_msgs::CameraInfo& bad_info, bool bad_is_labelled,
             const std::string& logged) {
    SCOPED_TRACE(name);
    const ros::Time bad_stamp = next();
    send(bad, bad_info, bad_stamp);
    const ros::Time good_stamp = next();
    send(goodImage(), infoFor(good_.cols, good_.rows), good_stamp);
    EXPECT_TRUE(waitForLabels(good_stamp)) << name << ": the good frame after it was lost";
    EXPECT_EQ(labelled(bad_stamp), bad_is_labelled) << name;
    if (!logged.empty()) {
      EXPECT_TRUE(waitForLog(logged)) << name << ": no error naming '" << logged << "'";
    }
  }
  ros::Time next() {
    stamp_ += ros::Duration(0.1);
    return stamp_;
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{2};
  ros::Publisher image_pub_, info_pub_;
  ros::Subscriber labels_sub_, rosout_sub_;
  std::mutex mutex_;
  std::set<ros::Time> labelled_;
  std::vector<std::string> log_;
  cv::Mat good_;
  double answer_timeout_ = 10.0;
  static ros::Time stamp_;  // shared by the tests: the nodelet sees one stream
};

ros::Time BadInput::stamp_{100.0};

TEST_F(BadInput, EveryProblemIsNamedAndNoLaterFrameIsLost) {
  // A first good frame: the nodelet is up.
  const ros::Time first = next();
  send(goodImage(), infoFor(good_.cols, good_.rows), first);
  ASSERT_TRUE(waitForLabels(first, 30.0));

  // Every encoding ROS defines that the nodelet does not take.
  const std::vector<std::string> encodings = {
      enc::RGB8,         enc::RGBA8,       enc::RGB16,        enc::RGBA16,       enc::BGR8,
      enc::BGRA8,        enc::BGR16,       enc::BGRA16,       enc::MONO8,        enc::MONO16,
      enc::TYPE_8UC1,    enc::TYPE_8UC2,   enc::TYPE_8UC3,    enc::TYPE_8UC4,    enc::TYPE_8SC1,
      enc::TYPE_8SC2,    enc::TYPE_8SC3,   enc::TYPE_8SC4,    enc::TYPE_16UC1,   enc::TYPE_16UC2,
      enc::TYPE_16UC3,   enc::TYPE_16UC4,  enc::TYPE_16SC1,   enc::TYPE_16SC2,   enc::TYPE_16SC3,
      enc::TYPE_16SC4,   enc::TYPE_32SC1,  enc::TYPE_32SC2,   enc::TYPE_32SC3,   enc::TYPE_32SC4,
      enc::TYPE_32FC1,   enc::TYPE_32FC2,  enc::TYPE_32FC3,   enc::TYPE_32FC4,   enc::TYPE_64FC1,
      enc::TYPE_64FC2,   enc::TYPE_64FC3,  enc::TYPE_64FC4,   enc::BAYER_RGGB8,  enc::BAYER_BGGR8,
      enc::BAYER_GBRG8,  enc::BAYER_GRBG8, enc::BAYER_RGGB16, enc::BAYER_BGGR16, enc::BAYER_GBRG16,
      enc::BAYER_GRBG16, enc::YUV422};
  // The nine it takes: mono8, 8UC1, mono16, 16UC1, and bgr8, rgb8, bgra8, rgba8 and yuv422 by
  // their luminance.
  int refused = 0, taken = 0;
  for (const std::string& e : encodings) {
    if (ir_terrain::ros_io::isSupportedEncoding(e)) {
      ++taken;
      continue;
    }
    sensor_msgs::Image bad;
    bad.encoding = e;
    bad.width = 64;
    bad.height = 48;
    const int bytes = e == enc::YUV422 ? 2 : enc::numChannels(e) * enc::bitDepth(e) / 8;
    bad.step = bad.width * bytes;
    bad.data.assign(static_cast<size_t>(bad.step) * bad.height, 7);
    check("encoding " + e, bad, infoFor(64, 48), false, "'" + e + "'");
    ++refused;
  }
  EXPECT_EQ(taken, 9);
  EXPECT_EQ(refused, static_cast<int>(encodings.size()) - 9);

  // Colour is taken by its luminance; a false-colour palette (channels that differ) is labelled
  // too, with a warning that its luminance may not follow temperature.
  cv::Mat palette;
  cv::applyColorMap(good_, palette, cv::COLORMAP_JET);
  check("false-colour bgr8",
        *cv_bridge::CvImage(std_msgs::Header(), enc::BGR8, palette).toImageMsg(), infoFor(640, 512),
        true, "false-colour palette");
  sensor_msgs::Image uyvy = ir_terrain::test::greyAsUyvy(good_);
  check("yuv422 grey", uyvy, infoFor(640, 512), true, "");
  sensor_msgs::Image odd_uyvy = uyvy;
  odd_uyvy.width -= 1;
  odd_uyvy.step = 2 * odd_uyvy.width;
  odd_uyvy.data.resize(static_cast<size_t>(odd_uyvy.step) * odd_uyvy.height);
  check("yuv422 of odd width", odd_uyvy, infoFor(639, 512), false, "odd width");

  sensor_msgs::Image empty;
  empty.encoding = enc::MONO8;
  check("empty image", empty, infoFor(640, 512), false, "empty image");

  cv::Mat tiny(1, 1, CV_8UC1, cv::Scalar(100)), odd, huge;
  cv::resize(good_, odd, {641, 513});
  cv::resize(good_, huge, {4608, 2592});
  auto mono8 = [](const cv::Mat& m) {
    return *cv_bridge::CvImage(std_msgs::Header(), enc::MONO8, m).toImageMsg();
  };
  check("1x1 image", mono8(tiny), infoFor(1, 1), true, "");
  check("odd-sized image", mono8(odd), infoFor(641, 513), true, "");
  check("image larger than 4K", mono8(huge), infoFor(4608, 2592), true, "");

  sensor_msgs::Image narrow_step = goodImage();
  narrow_step.step = narrow_step.width - 40;
  narrow_step.data.resize(static_cast<size_t>(narrow_step.step) * narrow_step.height);
  check("step smaller than the width", narrow_step, infoFor(640, 512), false, "step");
  sensor_msgs::Image short_data = goodImage();
  short_data.data.resize(short_data.data.size() / 2);
  check("data shorter than step x height", short_data, infoFor(640, 512), false, "bytes");
  cv::Mat good16;
  good_.convertTo(good16, CV_16U, 257);
  sensor_msgs::Image big_endian =
      *cv_bridge::CvImage(std_msgs::Header(), enc::MONO16, good16).toImageMsg();
  big_endian.is_bigendian = 1;
  check("big-endian 16-bit", big_endian, infoFor(640, 512), false, "big-endian");

  // camera_info problems cost the tracking of the frame, not its labels.
  sensor_msgs::CameraInfo zeros = infoFor(640, 512);
  zeros.K.fill(0.0);
  check("camera_info K of zeros", goodImage(), zeros, true,
        "K is all zero (the camera is not calibrated");
  sensor_msgs::CameraInfo fisheye = infoFor(640, 512);
  fisheye.distortion_model = "equidistant";
  fisheye.D = {0.1, 0.02, 0.0, 0.001};
  check("camera_info of a lens model the core cannot undo", goodImage(), fisheye, true,
        "distortion model = 'equidistant' with 4 coefficients");
  sensor_msgs::CameraInfo nans = infoFor(640, 512);
  nans.K[4] = std::nan("");
  check("camera_info K with NaN", goodImage(), nans, true, "fy = nan");
  check("camera_info of another size", goodImage(), infoFor(320, 256), true,
        "camera_info is 320x256 (after binning and ROI), the image 640x512");

  // Stamps: zero (labelled, not tracked), slightly back (stale: dropped), far back (a restart).
  send(goodImage(), infoFor(640, 512), ros::Time(0));
  const ros::Time after_zero = next();
  send(goodImage(), infoFor(640, 512), after_zero);
  EXPECT_TRUE(waitForLabels(after_zero));
  EXPECT_TRUE(labelled(ros::Time(0))) << "a frame stamped zero is labelled (not tracked)";
  EXPECT_TRUE(waitForLog("has no stamp"));
  const ros::Time stale = stamp_ - ros::Duration(0.25);
  send(goodImage(), infoFor(640, 512), stale);
  const ros::Time after_stale = next();
  send(goodImage(), infoFor(640, 512), after_stale);
  EXPECT_TRUE(waitForLabels(after_stale));
  EXPECT_FALSE(labelled(stale)) << "a stale frame was processed";
  EXPECT_TRUE(waitForLog("stale frame dropped"));
  stamp_ -= ros::Duration(50.0);
  const ros::Time restart = next();
  send(goodImage(), infoFor(640, 512), restart);
  EXPECT_TRUE(waitForLabels(restart)) << "the frame after time went back";
  EXPECT_TRUE(waitForLog("time went backwards"));

  // Images without camera_info: nothing to pair them with; the nodelet says so (once the input
  // has been quiet for 3 s). Images at 5 Hz (a pacing of publications, not a wait) until then.
  info_pub_.shutdown();
  const std::string no_info = "nothing publishes their camera_info";
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(15.0);
  while (!hasLogLine(no_info) && ros::WallTime::now() < until) {
    send(goodImage(), infoFor(640, 512), next(), false);
    ros::WallDuration(0.2).sleep();
  }
  EXPECT_TRUE(waitForLog(no_info)) << "no error about camera_info";
  info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("/ir/camera_info", 10);
  ASSERT_TRUE(waitFor([this] { return info_pub_.getNumSubscribers() > 0; }, 10.0,
                      "the nodelet subscribed to /ir/camera_info again"));
  const ros::Time back = next();
  send(goodImage(), infoFor(640, 512), back);
  EXPECT_TRUE(waitForLabels(back)) << "no answer once camera_info is back";
}

TEST_F(BadInput, AModelReloadKeepsTheOldModelWhenTheNewOneIsBad) {
  ros::NodeHandle nodelet_nh("/terrain");
  const std::string good_model = nodelet_nh.param<std::string>("model", "");
  ASSERT_FALSE(good_model.empty());
  // A truncated copy of the model file.
  const std::string truncated = "/tmp/ir_terrain_test_truncated_model.yml";
  {
    std::ifstream in(good_model);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(truncated) << text.substr(0, text.size() / 3);
  }
  auto reload = [&](const std::string& path) {
    nodelet_nh.setParam("model", path);
    std_srvs::Trigger call;
    EXPECT_TRUE(ros::service::call("/terrain/reload_model", call));
    return call.response;
  };
  auto answered = [&] {
    const ros::Time stamp = next();
    send(goodImage(), infoFor(good_.cols, good_.rows), stamp);
    return waitForLabels(stamp);
  };
  ASSERT_TRUE(ros::service::waitForService("/terrain/reload_model", ros::Duration(20.0)));
  ASSERT_TRUE(answered());

  const auto bad = reload(truncated);
  EXPECT_FALSE(bad.success);
  EXPECT_NE(bad.message.find(truncated), std::string::npos) << bad.message;
  EXPECT_NE(bad.message.find("not changed"), std::string::npos) << bad.message;
  EXPECT_TRUE(answered()) << "no labels after a refused model";
  const auto missing = reload("/nonexistent/model.yml");
  EXPECT_FALSE(missing.success) << missing.message;
  EXPECT_TRUE(answered());

  // A good model (another classifier) replaces it between frames.
  const std::string nn = good_model.substr(0, good_model.rfind('/')) + "/nn.yml.gz";
  const auto good = reload(nn);
  EXPECT_TRUE(good.success) << good.message;
  EXPECT_NE(good.message.find("(nn)"), std::string::npos) << good.message;
  EXPECT_TRUE(answered()) << "no labels with the new model";

  // The same through dynamic_reconfigure: a bad path is refused and the parameter reverts.
  dynamic_reconfigure::Reconfigure set;
  dynamic_reconfigure::StrParameter model_param;
  model_param.name = "model";
  model_param.value = truncated;
  set.request.config.strs.push_back(model_param);
  ASSERT_TRUE(ros::service::call("/terrain/set_parameters", set));
  std::string now_model;
  for (const auto& p : set.response.config.strs) {
    if (p.name == "model") now_model = p.value;
  }
  EXPECT_EQ(now_model, nn) << "the refused model path was kept in the configuration";
  EXPECT_TRUE(answered());
  std::remove(truncated.c_str());
}

// The nodelet started with a model file that does not exist (model_recovery.test): it stays up,
// says why on /diagnostics, counts the frames it cannot process, and takes a model by
// ~reload_model without a restart.
class BadModelAtStartUp : public BadInput {
 protected:
  void SetUp() override {
    diagnostics_sub_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 50, [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          for (const auto& status : m->status) {
            if (status.name.find("pipeline") == std::string::npos) continue;
            level_ = status.level;
            message_ = status.message;
            for (const auto& kv : status.values) values_[kv.key] = kv.value;
          }
        });
    BadInput::SetUp();
  }
  bool pipelineSays(int level, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    return level_ == level && message_.find(text) != std::string::npos;
  }
  std::string value(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    return values_.count(key) ? values_.at(key) : "";
  }
  std::string message() {
    std::lock_guard<std::mutex> lock(mutex_);
    return message_;
  }
  ros::Subscriber diagnostics_sub_;
  int level_ = -1;
  std::string message_;
  std::map<std::string, std::string> values_;
};

TEST_F(BadModelAtStartUp, StaysUpSaysWhyAndTakesAModelByReload) {
  ros::NodeHandle nodelet_nh("/terrain");
  const std::string bad = nodelet_nh.param<std::string>("model", "");
  const std::string good = ros::NodeHandle("~").param<std::string>("good_model", "");
  ASSERT_FALSE(bad.empty());
  ASSERT_FALSE(good.empty()) << "~good_model";
  const int kError = diagnostic_msgs::DiagnosticStatus::ERROR;
  ASSERT_TRUE(waitFor([&] { return pipelineSays(kError, bad); }, answer_timeout_,
                      "an ERROR on /diagnostics naming " + bad))
      << "last message: " << message();
  EXPECT_TRUE(pipelineSays(kError, "~reload_model")) << "it does not say how to recover";

  // Frames meanwhile: counted, not answered.
  const ros::Time early = next();
  send(goodImage(), infoFor(good_.cols, good_.rows), early);
  EXPECT_TRUE(waitFor([&] { return value("frames without a model (not processed)") == "1"; },
                      answer_timeout_, "the frame counted as without a model"));
  EXPECT_FALSE(labelled(early));

  ASSERT_TRUE(ros::service::waitForService("/terrain/reload_model", ros::Duration(20.0)));
  auto reload = [&](const std::string& path) {
    nodelet_nh.setParam("model", path);
    std_srvs::Trigger call;
    EXPECT_TRUE(ros::service::call("/terrain/reload_model", call));
    return call.response;
  };
  const auto still_bad = reload("/nonexistent/another_model.yml");
  EXPECT_FALSE(still_bad.success);
  EXPECT_NE(still_bad.message.find("none loaded"), std::string::npos) << still_bad.message;
  const auto loaded = reload(good);
  EXPECT_TRUE(loaded.success) << loaded.message;

  const ros::Time after = next();
  send(goodImage(), infoFor(good_.cols, good_.rows), after);
  EXPECT_TRUE(waitForLabels(after)) << "no labels once a model was loaded";
  EXPECT_TRUE(waitFor([&] { return value("model") == good && !pipelineSays(kError, ""); },
                      answer_timeout_, "the diagnostics without the ERROR, naming " + good))
      << "last message: " << message();
}

}  // namespace
