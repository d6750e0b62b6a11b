// `ir_terrain simulate`: renders an IR drive into a dataset folder (and optionally a rosbag).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/offline/visualization/contact_sheet.h"
#ifdef IR_TERRAIN_WITH_ROSBAG
#include "ir_terrain/ros/drive_bag_writer.h"
#endif
#include "progress_bar.h"

namespace ir_terrain::tools {

namespace {

void requireRange(const ArgumentParser& p, const std::string& name, double lo, double hi) {
  const double v = p.getDouble(name);
  if (!(v >= lo && v <= hi)) {
    throw UsageError("ir_terrain simulate: --" + name + " = " + p.get(name) + ": must be in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

}  // namespace

int runSimulate(const Arguments& args) {
  ArgumentParser p("simulate",
                   "Renders an IR drive along a track through grass and trees, with exact ground\n"
                   "truth: images/, labels/, camera.yaml, poses.txt, train.txt, test.txt.");
  p.addOption("out", "dataset folder to write", "");
  using offline::simulation::DefaultDrive;
  p.addOption("frames", "number of frames",
              std::to_string(offline::simulation::DefaultDrive::kFrames));
  p.addOption("seed", "seed of the world, the drive and the noise",
              std::to_string(offline::simulation::DefaultDrive::kSeed));
  p.addOption("width", "image width in pixels", "640");
  p.addOption("height", "image height in pixels", "512");
  p.addOption("hfov", "horizontal field of view in degrees", "50");
  p.addOption("camera", "camera_info YAML whose intrinsics replace width/height/hfov", "", true);
  p.addOption("distortion",
              "lens distortion k1,k2,p1,p2[,k3] (plumb_bob, written to camera_info D; replaces "
              "--camera's)",
              "", true);
  p.addOption("fps", "frame rate in Hz", "30");
  p.addOption("speed", "driving speed in m/s", "4");
  p.addOption("camera-height", "camera height above the ground in m", "1.6");
  p.addOption("tilt", "camera tilt below the horizontal in degrees", "7");
  p.addOption("noise", "sensor noise sigma in grey levels (0 = off)", "1.5");
  p.addOption("vignetting", "relative brightness loss at the corners (0 = off)", "0.15");
  p.addOption("gain-drift", "relative amplitude of a slow gain drift (0 = off)", "0");
  p.addOption("bit-depth", "8 (mono8) or 16 (mono16, a narrow band of raw counts)", "8");
  p.addOption("ponds",
              "ponds per hectare (0-25): water, a fourth class (label 4, written to "
              "classes.yaml); 0 keeps the method's three",
              "0");
  p.addRepeated("texture", "CLASS=PNG: tile a grayscale image over class grass, trees or road");
  p.addOption("texture-tile", "metres covered by the width of a --texture image", "2");
  p.addOption("train", "frames in the default training split",
              std::to_string(offline::simulation::DefaultDrive::kTrainFrames));
  p.addOption("test", "frames in the default test split",
              std::to_string(offline::simulation::DefaultDrive::kTestFrames));
  p.addOption("guard", "frames kept out of training on each side of a test frame",
              std::to_string(offline::simulation::DefaultDrive::kGuardFrames));
#ifdef IR_TERRAIN_WITH_ROSBAG
  p.addOption("bag",
              "also write a rosbag with /ir/image_raw, /ir/camera_info, /tf (the true camera and "
              "base_link) and /tf_static (the mounting base_link -> ir_optical)",
              "", true);
#else
  p.addOption("bag", "(not in this build: a build without ROS cannot write rosbags)", "", true);
#endif
  p.addOption("contact-sheet", "write a PNG of a few frames beside their label maps", "", true);
  p.addOption("threads", "rendering threads (0 = all cores)", "0");
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }

  const int frames = p.getInt("frames");
  if (frames < 1 || frames > 100000) {
    throw UsageError("ir_terrain simulate: --frames = " + p.get("frames") +
                     ": must be in [1, 100000]");
  }
  const int seed = p.getInt("seed");
  if (seed < 0)
    throw UsageError("ir_terrain simulate: --seed = " + p.get("seed") + ": must be >= 0");
  requireRange(p, "fps", 0.1, 1000);
  requireRange(p, "speed", 0, 40);
  requireRange(p, "camera-height", 0.3, 20);
  requireRange(p, "tilt", -45, 45);
  requireRange(p, "noise", 0, 50);
  requireRange(p, "vignetting", 0, 0.9);
  requireRange(p, "gain-drift", 0, 0.5);
  requireRange(p, "texture-tile", 0.01, 1000);
  const int bit_depth = p.getInt("bit-depth");
  if (bit_depth != 8 && bit_depth != 16) {
    throw UsageError("ir_terrain simulate: --bit-depth = " + p.get("bit-depth") +
                     ": must be 8 or 16");
  }

  offline::simulation::SimulationParams params;
  if (p.has("camera")) {
    try {
      params.intrinsics = common::readCameraYaml(p.get("camera"));
    } catch (const common::Error& e) {
      throw UsageError(std::string("ir_terrain simulate: --camera: ") + e.what());
    }
  } else {
    const int width = p.getInt("width"), height = p.getInt("height");
    if (width < 16 || width > 8192) {
      throw UsageError("ir_terrain simulate: --width = " + p.get("width") +
                       ": must be in [16, 8192]");
    }
    if (height < 16 || height > 8192) {
      throw UsageError("ir_terrain simulate: --height = " + p.get("height") +
                       ": must be in [16, 8192]");
    }
    requireRange(p, "hfov", 5, 170);
    params.intrinsics =
        common::CameraIntrinsics::fromFieldOfView(width, height, p.getDouble("hfov"));
  }
  if (p.has("distortion")) {
    const std::vector<double> d = p.getDoubles("distortion");
    if (d.size() != 4 && d.size() != 5) {
      throw UsageError("ir_terrain simulate: --distortion = " + p.get("distortion") +
                       ": must be 4 or 5 numbers, k1,k2,p1,p2[,k3]");
    }
    params.intrinsics.distortion_model = "plumb_bob";
    params.intrinsics.distortion = d;
    params.intrinsics.distortion.resize(5, 0.0);
    try {
      params.intrinsics.validate();
    } catch (const common::Error& e) {
      throw UsageError(std::string("ir_terrain simulate: --distortion: ") + e.what());
    }
  }
  params.setSeed(static_cast<std::uint32_t>(seed));
  params.drive.fps = p.getDouble("fps");
  params.drive.speed_mps = p.getDouble("speed");
  params.drive.camera_height_m = p.getDouble("camera-height");
  params.drive.tilt_down_deg = p.getDouble("tilt");
  params.sensor.noise_sigma = p.getDouble("noise");
  params.sensor.vignetting = p.getDouble("vignetting");
  params.sensor.gain_drift = p.getDouble("gain-drift");
  params.sensor.bit_depth = bit_depth;
  params.texture_tile_m = p.getDouble("texture-tile");
  params.world.ponds_per_hectare = p.getDouble("ponds");
  try {
    params.world.validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain simulate: --ponds: ") + e.what());
  }
  for (const auto& spec : p.getAll("texture")) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos) {
      throw UsageError("ir_terrain simulate: --texture = '" + spec + "': expected CLASS=PNG");
    }
    const std::string name = spec.substr(0, eq), file = spec.substr(eq + 1);
    int label = 0;
    try {
      label = common::ClassSet::method().labelOf(name);  // the textured classes
    } catch (const common::InvalidParameter& e) {
      throw UsageError(std::string("ir_terrain simulate: --texture: ") + e.what());
    }
    if (!std::filesystem::exists(file)) {
      throw UsageError("ir_terrain simulate: --texture " + spec + ": file '" + file +
                       "' does not exist");
    }
    params.texture_files[label - 1] = file;
  }
  params.fitWorldToDrive(frames);
  const int train = p.getInt("train"), test = p.getInt("test");
  offline::dataset::DriveSplit split;
  try {
    split = offline::dataset::makeDriveSplit(frames, train, test, std::max(0, p.getInt("guard")));
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain simulate: --train/--test: ") + e.what());
  }
  if (const int threads = p.getInt("threads"); threads > 0) cv::setNumThreads(threads);

  offline::simulation::DriveSimulation sim(params);
  const std::string out = p.get("out");
  offline::dataset::DatasetWriter writer(out, params.intrinsics, sim.world().classes());
#ifdef IR_TERRAIN_WITH_ROSBAG
  std::unique_ptr<ros_io::DriveBagWriter> bag;
  if (p.has("bag")) {
    bag = std::make_unique<ros_io::DriveBagWriter>(p.get("bag"), params.intrinsics,
                                                   params.drive.baseTCamera());
  }
#else
  if (p.has("bag")) {
    throw UsageError(
        "ir_terrain simulate: --bag needs rosbag, and this ir_terrain was built without "
        "ROS (the plain CMake build); build the catkin package for bags");
  }
#endif

  std::vector<cv::Mat> sheet_images, sheet_labels;
  std::vector<std::string> captions;
  const int sheet_frames = std::min(frames, 6);
  ProgressBar progress("simulate", frames);
  const auto start = std::chrono::steady_clock::now();
  cv::Mat image, labels;
  common::StampedPose pose;
  for (int i = 0; i < frames; ++i) {
    sim.renderFrame(i, image, labels, pose);
    writer.addFrame(i, image, labels, pose);
#ifdef IR_TERRAIN_WITH_ROSBAG
    if (bag) bag->write(image, pose);
#endif
    const int step = std::max(1, frames / sheet_frames);
    if (i % step == 0 && static_cast<int>(sheet_images.size()) < sheet_frames) {
      sheet_images.push_back(image.clone());
      sheet_labels.push_back(labels.clone());
      captions.push_back("frame " + offline::dataset::frameName(i));
    }
    progress.update(i + 1);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.finish();
  writer.writePoses();
  writer.writeSplit("train", split.train);
  writer.writeSplit("test", split.test);
#ifdef IR_TERRAIN_WITH_ROSBAG
  bag.reset();  // closes the bag before the summary
#endif
  std::printf("simulate: %d frames of %dx%d in %.1f s (%.1f ms/frame) -> %s\n", frames,
              params.intrinsics.width, params.intrinsics.height, seconds, 1000 * seconds / frames,
              out.c_str());
  std::printf("simulate: split %zu training and %zu test frames (train.txt, test.txt)\n",
              split.train.size(), split.test.size());
  if (p.has("bag")) std::printf("simulate: bag %s\n", p.get("bag").c_str());
  if (p.has("contact-sheet")) {
    const cv::Mat sheet = offline::visualization::makeContactSheet(
        sheet_images, sheet_labels, captions, sim.world().classes(), 2, 640);
    if (!cv::imwrite(p.get("contact-sheet"), sheet)) {
      throw common::FileFormatError(p.get("contact-sheet") + ": cannot write the contact sheet");
    }
    std::printf("simulate: contact sheet %s\n", p.get("contact-sheet").c_str());
  }
  return 0;
}

}  // namespace ir_terrain::tools
