// Benchmarks of the terrain stages on the default drive (640x512), beside OpenCV's ORB on the
// same frame: classification of 1,500 features by the shipped models, segmentation from 1,500
// features (splatting vs the direct formula), and a whole frame through the pipeline.
// Registered statically; main() is in ir_terrain_bench.cpp (single thread).
#include <benchmark/benchmark.h>
#include <opencv2/features2d.hpp>

#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/segmentation/membership_segmenter.h"
#include "ir_terrain/simulation/drive_simulation.h"

namespace {

using namespace ir_terrain;

/// Frame 100 of the default drive, rendered once.
const cv::Mat& driveFrame() {
  static const cv::Mat frame = [] {
    simulation::DriveSimulation sim(simulation::DefaultDrive::params());
    cv::Mat image, labels;
    StampedPose pose;
    sim.renderFrame(100, image, labels, pose);
    return image;
  }();
  return frame;
}

std::shared_ptr<const learning::TerrainModel> shippedModel(const std::string& file) {
  return std::make_shared<learning::TerrainModel>(
      learning::loadModel(std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/" + file));
}

/// 1,500 descriptors of the default drive, as classifiers see them.
const cv::Mat& descriptors1500() {
  static const cv::Mat d = [] {
    USurfParams p = shippedModel("mlp-lm.yml")->features;
    p.selection.cell_size_px = 10;  // enough cells for 1,500 features on one frame
    p.selection.max_features = 1500;
    USurf usurf(p);
    std::vector<cv::KeyPoint> kps;
    cv::Mat out;
    usurf.detectAndDescribe(driveFrame(), kps, out);
    return out;
  }();
  return d;
}

void BM_UsurfTerrain(benchmark::State& state) {
  USurf usurf(shippedModel("mlp-lm.yml")->features);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    usurf.detectAndDescribe(driveFrame(), kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
  state.counters["features"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_UsurfTerrain)
    ->Name("BM_USurf36_DetectDescribe/drive640")
    ->Unit(benchmark::kMillisecond);

void BM_OrbDrive(benchmark::State& state) {
  auto orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    orb->detectAndCompute(driveFrame(), cv::noArray(), kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
  state.counters["features"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_OrbDrive)->Name("BM_OrbDetectCompute1500/drive640")->Unit(benchmark::kMillisecond);

void BM_Classify1500(benchmark::State& state, const std::string& file) {
  const auto model = shippedModel(file);
  const cv::Mat& d = descriptors1500();
  cv::Mat memberships;
  for (auto _ : state) {
    model->classifier->classify(d, memberships);
    benchmark::DoNotOptimize(memberships.data);
  }
  state.counters["features"] = d.rows;
}
BENCHMARK_CAPTURE(BM_Classify1500, nn, std::string("nn.yml.gz"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Classify1500, mlp_lm, std::string("mlp-lm.yml"))
    ->Unit(benchmark::kMicrosecond);

void plantedFeatures(std::vector<cv::Point2f>& positions, cv::Mat& memberships) {
  cv::RNG rng(1);
  positions.resize(1500);
  memberships.create(1500, kNumClasses, CV_32F);
  for (auto& p : positions) p = {rng.uniform(0.f, 640.f), rng.uniform(0.f, 512.f)};
  rng.fill(memberships, cv::RNG::UNIFORM, 0.0, 1.0);
}

void BM_Segment1500(benchmark::State& state) {
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(positions, memberships);
  SegmentationParams p;
  p.grid_factor = static_cast<int>(state.range(0));
  MembershipSegmenter segmenter(p);
  Segmentation out;
  for (auto _ : state) {
    segmenter.segment(positions, memberships, {640, 512}, out);
    benchmark::DoNotOptimize(out.labels.data);
  }
}
BENCHMARK(BM_Segment1500)->ArgName("grid")->Arg(1)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_SegmentDirect1500(benchmark::State& state) {
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(positions, memberships);
  Segmentation out;
  for (auto _ : state) {
    MembershipSegmenter::segmentDirect(positions, memberships, {640, 512}, SegmentationParams(),
                                       out);
    benchmark::DoNotOptimize(out.labels.data);
  }
}
BENCHMARK(BM_SegmentDirect1500)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_TerrainFrame(benchmark::State& state, const std::string& file) {
  TerrainPipeline pipeline(shippedModel(file));
  FrameResult result;
  for (auto _ : state) {
    pipeline.process(driveFrame(), result);
    benchmark::DoNotOptimize(result.segmentation.labels.data);
  }
  state.counters["features"] = static_cast<double>(result.keypoints.size());
  state.counters["features_ms"] = result.times.features_ms;
  state.counters["classify_ms"] = result.times.classify_ms;
  state.counters["segment_ms"] = result.times.segment_ms;
}
BENCHMARK_CAPTURE(BM_TerrainFrame, nn, std::string("nn.yml.gz"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TerrainFrame, mlp_lm, std::string("mlp-lm.yml"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
