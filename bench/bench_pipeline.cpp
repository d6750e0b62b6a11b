// The whole per-frame pipeline (gain, U-SURF features, matching, classification, segmentation,
// relative pose and pose filters) on a stretch of the default drive at 640x512, one thread,
// side by side with OpenCV's ORB detect-and-compute of 1,500 features on the same frames.
// BM_Pipeline/drive640 also reports ORB's time on those frames, measured in the same process
// just before, and the ratio of the two (goal: <= 2).
// Registered statically; main() is in ir_terrain_bench.cpp (single thread).
#include <benchmark/benchmark.h>
#include <opencv2/features2d.hpp>

#include <algorithm>

#include "drive_stretch.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"

namespace {

using namespace ir_terrain;

using bench::DriveStretch;
using bench::threadCpuMs;

/// Frames 60-119 of the default drive, rendered once.
const DriveStretch& driveStretch() {
  static const DriveStretch stretch = bench::renderDriveStretch(60, 60);
  return stretch;
}

/// ORB's CPU time per frame on the stretch (median of three rounds), in the benchmark's own
/// measure (CPU time), so that the ratio does not depend on what else the machine runs.
double orbMsPerFrame(const DriveStretch& s) {
  cv::Ptr<cv::ORB> orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::vector<double> ms;
  for (int round = 0; round < 3; ++round) {
    for (const cv::Mat& image : s.images) {
      const double start = threadCpuMs();
      orb->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
      ms.push_back(threadCpuMs() - start);
    }
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

void BM_Pipeline(benchmark::State& state, const std::string& model_file) {
  const DriveStretch& s = driveStretch();
  const double orb_ms = orbMsPerFrame(s);
  pipeline::TerrainPipeline pipeline(std::make_shared<learning::TerrainModel>(
      learning::loadModel(std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/" + model_file)));
  pipeline::FrameResult result;
  size_t i = 0;
  double lap = 0;  // the stretch repeats with later stamps, so tracking never jumps back
  pipeline::StageTimes sum;
  for (auto _ : state) {
    const size_t k = i % s.images.size();
    if (i > 0 && k == 0) {
      lap += s.stamps.back() - s.stamps.front() + (s.stamps[1] - s.stamps[0]);
      pipeline.resetTracking();  // the scene starts again
    }
    pipeline.process(s.images[k], s.stamps[k] + lap, s.intrinsics, result);
    benchmark::DoNotOptimize(result.segmentation.labels.data);
    sum.features_ms += result.times.features_ms;
    sum.match_ms += result.times.match_ms;
    sum.classify_ms += result.times.classify_ms;
    sum.segment_ms += result.times.segment_ms;
    sum.pose_ms += result.times.pose_ms;
    ++i;
  }
  const double n = static_cast<double>(std::max<size_t>(1, i));
  state.counters["features_ms"] = sum.features_ms / n;
  state.counters["match_ms"] = sum.match_ms / n;
  state.counters["classify_ms"] = sum.classify_ms / n;
  state.counters["segment_ms"] = sum.segment_ms / n;
  state.counters["pose_ms"] = sum.pose_ms / n;
  state.counters["orb1500_ms"] = orb_ms;
  // CPU time per frame over ORB's (Google Benchmark's rates are per CPU second).
  state.counters["ratio_to_orb"] = benchmark::Counter(
      orb_ms * 1e-3, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_Pipeline, drive640, std::string("mlp-lm.yml"))
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0);
BENCHMARK_CAPTURE(BM_Pipeline, drive640_nn, std::string("nn.yml.gz"))
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0);

void BM_OrbStretch(benchmark::State& state) {
  const DriveStretch& s = driveStretch();
  cv::Ptr<cv::ORB> orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  size_t i = 0;
  for (auto _ : state) {
    orb->detectAndCompute(s.images[i++ % s.images.size()], cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}
BENCHMARK(BM_OrbStretch)
    ->Name("BM_OrbDetectCompute1500/drive640_stretch")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0);

}  // namespace
