#include "ir_terrain/offline/simulation/drive_simulation.h"

#include <algorithm>

namespace ir_terrain::offline::simulation {

void SimulationParams::setSeed(std::uint32_t seed) {
  world.seed = seed;
  drive.seed = seed;
  appearance.seed = seed;
  sensor.seed = seed;
}

void SimulationParams::fitWorldToDrive(int frames) {
  const double length = drive.speed_mps * std::max(frames, 1) / drive.fps;
  // The road is longer than the drive along x only by its bends, so this bounds the region.
  world.x_min_m = drive.start_x_m - 40;
  world.x_max_m = drive.start_x_m + length + render.max_range_m;
  world.y_half_extent_m = std::min(render.max_range_m, 200.0);
}

SimulationParams DefaultDrive::params() {
  SimulationParams p;
  p.setSeed(kSeed);
  p.fitWorldToDrive(kFrames);
  return p;
}

DriveSimulation::DriveSimulation(const SimulationParams& params) : params_(params) {
  params_.intrinsics.validate();
  world_ = std::make_unique<TerrainWorld>(params_.world);
  trajectory_ = std::make_unique<DriveTrajectory>(*world_, params_.drive);
  IrAppearance::TextureOverrides overrides;
  for (int c = 0; c < IrAppearance::kTexturedClasses; ++c) {
    if (!params_.texture_files[c].empty()) {
      overrides[c] = ImageTexture::load(params_.texture_files[c], params_.texture_tile_m);
    }
  }
  appearance_ = std::make_unique<IrAppearance>(*world_, params_.appearance, std::move(overrides));
  sensor_ = std::make_unique<SensorModel>(params_.sensor);
  renderer_ = std::make_unique<IrRenderer>(*world_, *appearance_, *sensor_, params_.intrinsics,
                                           params_.render);
}

void DriveSimulation::renderFrame(int index, cv::Mat& image, cv::Mat& labels,
                                  common::StampedPose& pose) {
  pose = trajectory_->frame(index);
  renderer_->render(pose.world_T_camera, index, index / params_.drive.fps, image, labels);
}

}  // namespace ir_terrain::offline::simulation
