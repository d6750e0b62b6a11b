// The whole simulator behind `ir_terrain simulate`: world, drive, appearance, sensor and
// renderer assembled from one parameter struct, rendering frame by frame.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/offline/simulation/drive_trajectory.h"
#include "ir_terrain/offline/simulation/ir_appearance.h"
#include "ir_terrain/offline/simulation/ir_renderer.h"
#include "ir_terrain/offline/simulation/sensor_model.h"
#include "ir_terrain/offline/simulation/terrain_world.h"

namespace ir_terrain::offline::simulation {

struct SimulationParams {
  common::CameraIntrinsics intrinsics = common::CameraIntrinsics::fromFieldOfView(640, 512, 50.0);
  WorldParams world;
  DriveParams drive;
  AppearanceParams appearance;
  SensorParams sensor;
  RenderParams render;
  /// Per class (index = label - 1): a grayscale image tiled in world coordinates instead of
  /// the procedural texture, and the metres its width covers.
  std::array<std::string, IrAppearance::kTexturedClasses> texture_files;
  double texture_tile_m = 2.0;

  /// One seed for everything (world, bumps, textures, noise).
  void setSeed(std::uint32_t seed);
  /// Sizes the world's region to hold a drive of `frames` frames and what the camera sees.
  void fitWorldToDrive(int frames);
};

/// The default drive, the project's bundled data: what `ir_terrain simulate` renders with no
/// options, what the shipped models are trained on and what scripts/demo replays.
struct DefaultDrive {
  static constexpr int kFrames = 240;
  static constexpr int kTrainFrames = 70;
  static constexpr int kTestFrames = 10;
  static constexpr int kGuardFrames = 4;
  static constexpr std::uint32_t kSeed = 1;
  /// SimulationParams of the default drive (seeded and sized for kFrames).
  static SimulationParams params();
};

class DriveSimulation {
 public:
  explicit DriveSimulation(const SimulationParams& params);

  /// Renders frame `index`: image (CV_8UC1 or CV_16UC1), labels (CV_8UC1) and its pose.
  void renderFrame(int index, cv::Mat& image, cv::Mat& labels, common::StampedPose& pose);

  const TerrainWorld& world() const { return *world_; }
  const DriveTrajectory& trajectory() const { return *trajectory_; }
  const common::CameraIntrinsics& intrinsics() const { return params_.intrinsics; }

 private:
  SimulationParams params_;
  std::unique_ptr<TerrainWorld> world_;
  std::unique_ptr<DriveTrajectory> trajectory_;
  std::unique_ptr<IrAppearance> appearance_;
  std::unique_ptr<SensorModel> sensor_;
  std::unique_ptr<IrRenderer> renderer_;
};

}  // namespace ir_terrain::offline::simulation
