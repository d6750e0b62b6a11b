// Shared by the pipeline benchmarks (bench_pipeline.cpp, pipeline_scaling.cpp): a stretch of
// consecutive frames of the default drive, and the CPU time of the calling thread.
#pragma once

#include <ctime>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/offline/simulation/drive_simulation.h"

namespace ir_terrain::bench {

struct DriveStretch {
  std::vector<cv::Mat> images;
  std::vector<double> stamps;
  common::CameraIntrinsics intrinsics;
};

/// Frames first .. first + count - 1 of the default drive, rendered at width x height with the
/// default drive's 50 deg field of view.
inline DriveStretch renderDriveStretch(int first, int count, int width = 640, int height = 512) {
  offline::simulation::SimulationParams params = offline::simulation::DefaultDrive::params();
  params.intrinsics = common::CameraIntrinsics::fromFieldOfView(width, height, 50.0);
  offline::simulation::DriveSimulation sim(params);
  DriveStretch s;
  s.intrinsics = sim.intrinsics();
  for (int i = first; i < first + count; ++i) {
    cv::Mat image, labels;
    common::StampedPose pose;
    sim.renderFrame(i, image, labels, pose);
    s.images.push_back(image);
    s.stamps.push_back(pose.stamp);
  }
  return s;
}

/// CPU time of this thread, ms: less disturbed than wall time by what else the machine runs.
inline double threadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

}  // namespace ir_terrain::bench
