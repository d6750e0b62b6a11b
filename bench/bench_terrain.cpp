// Benchmarks of the terrain stages on the default drive (640x512), beside OpenCV's ORB on the
// same frame: classification of 1,500 features by the shipped models and by NN variants trained
// here on the default drive's training frames (the old FLANN search over the whole edited set
// beside the exact search, with and without condensing), segmentation from 1,500 features
// (splatting vs the direct formula), and a whole frame through the pipeline.
// Registered statically; main() is in ir_terrain_bench.cpp (single thread).
#include <algorithm>
#include <map>
#include <tuple>
#include <utility>

#include <benchmark/benchmark.h>
#include <opencv2/features2d.hpp>

#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/offline/training/classifier_training.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/segmentation/membership_segmenter.h"

namespace {

using namespace ir_terrain;

/// Frame 100 of the default drive, rendered once.
const cv::Mat& driveFrame() {
  static const cv::Mat frame = [] {
    offline::simulation::DriveSimulation sim(offline::simulation::DefaultDrive::params());
    cv::Mat image, labels;
    common::StampedPose pose;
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
    features::USurfParams p = shippedModel("mlp-lm.yml")->features;
    // Enough cells and a low enough threshold for 1,500 features on one frame (the terrain
    // settings give 753, and 1,269 with these cells alone).
    p.selection.cell_size_px = 10;
    p.detector.hessian_threshold /= 4;
    p.selection.max_features = 1500;
    features::USurf usurf(p);
    std::vector<cv::KeyPoint> kps;
    cv::Mat out;
    usurf.detectAndDescribe(driveFrame(), kps, out);
    return out;
  }();
  return d;
}

void BM_UsurfTerrain(benchmark::State& state) {
  features::USurf usurf(shippedModel("mlp-lm.yml")->features);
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

/// The edited training set of the default drive's training frames, as `ir_terrain train` makes
/// it (rendered and extracted once, about half a minute).
const offline::training::TrainingSet& defaultDriveTrainingSet() {
  static const offline::training::TrainingSet set = [] {
    using offline::simulation::DefaultDrive;
    offline::simulation::DriveSimulation sim(offline::simulation::DefaultDrive::params());
    const offline::dataset::DriveSplit split = offline::dataset::makeDriveSplit(
        offline::simulation::DefaultDrive::kFrames, offline::simulation::DefaultDrive::kTrainFrames,
        offline::simulation::DefaultDrive::kTestFrames,
        offline::simulation::DefaultDrive::kGuardFrames);
    offline::training::ExtractionParams extraction;
    extraction.features = shippedModel("mlp-lm.yml")->features;
    features::USurf usurf(extraction.features);
    offline::training::TrainingSet raw;
    for (size_t i = 0; i < split.train.size(); ++i) {
      cv::Mat image, labels;
      common::StampedPose pose;
      sim.renderFrame(split.train[i], image, labels, pose);
      offline::training::extractLabelledFeatures(usurf, image, labels, extraction,
                                                 static_cast<int>(i), raw);
    }
    return offline::training::editTrainingSet(raw, offline::training::EditingParams());
  }();
  return set;
}

/// An NN trained here (once per variant): `margin` < 0 keeps every edited feature, otherwise
/// condensing's margin; `row_budget` is the exact search's (0: exact).
std::shared_ptr<learning::TerrainClassifier> defaultDriveNn(learning::NeighborSearch search,
                                                            double margin, int row_budget) {
  static std::map<std::tuple<learning::NeighborSearch, double, int>,
                  std::shared_ptr<learning::TerrainClassifier>>
      trained;
  auto& classifier = trained[{search, margin, row_budget}];
  if (!classifier) {
    offline::training::ClassifierTrainingParams params;
    params.classifier = learning::ClassifierKind::kNearestNeighbor;
    params.nn.search = search;
    params.nn.pruned.row_budget = row_budget;
    params.condense = margin >= 0;
    params.condensing.margin = std::max(0.0, margin);
    classifier = offline::training::trainClassifier(defaultDriveTrainingSet(), params);
  }
  return classifier;
}

void BM_ClassifyNn1500(benchmark::State& state, learning::NeighborSearch search, double margin,
                       int row_budget) {
  const auto classifier = defaultDriveNn(search, margin, row_budget);
  const cv::Mat& d = descriptors1500();
  cv::Mat memberships;
  for (auto _ : state) {
    classifier->classify(d, memberships);
    benchmark::DoNotOptimize(memberships.data);
  }
  state.counters["features"] = d.rows;
  state.counters["prototypes"] =
      dynamic_cast<const learning::NearestNeighborClassifier&>(*classifier).descriptors().rows;
}
using learning::NeighborSearch;
BENCHMARK_CAPTURE(BM_ClassifyNn1500, flann_4trees_64checks_all_edited,
                  learning::NeighborSearch::kFlann, -1.0, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, exact_all_edited, learning::NeighborSearch::kExact, -1.0, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, flann_4trees_64checks_condensed_margin_0_1,
                  learning::NeighborSearch::kFlann, 0.1, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, exact_condensed_margin_0_15, learning::NeighborSearch::kExact,
                  0.15, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, budget_1000_condensed_margin_0_1,
                  learning::NeighborSearch::kExact, 0.1, 1000)
    ->Unit(benchmark::kMicrosecond);
// The shipped model's settings (the defaults of `ir_terrain train`).
BENCHMARK_CAPTURE(BM_ClassifyNn1500, budget_1500_condensed_margin_0_1,
                  learning::NeighborSearch::kExact, 0.1, 1500)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, budget_2000_condensed_margin_0_1,
                  learning::NeighborSearch::kExact, 0.1, 2000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, exact_condensed_margin_0_1, learning::NeighborSearch::kExact,
                  0.1, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, exact_condensed_margin_0_05, learning::NeighborSearch::kExact,
                  0.05, 0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ClassifyNn1500, exact_condensed_hart, learning::NeighborSearch::kExact, 0.0, 0)
    ->Unit(benchmark::kMicrosecond);

void plantedFeatures(std::vector<cv::Point2f>& positions, cv::Mat& memberships,
                     int class_count = 3) {
  cv::RNG rng(1);
  positions.resize(1500);
  memberships.create(1500, class_count, CV_32F);
  for (auto& p : positions) p = {rng.uniform(0.f, 640.f), rng.uniform(0.f, 512.f)};
  rng.fill(memberships, cv::RNG::UNIFORM, 0.0, 1.0);
}

void BM_Segment1500(benchmark::State& state) {
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(positions, memberships);
  segmentation::SegmentationParams p;
  p.grid_factor = static_cast<int>(state.range(0));
  segmentation::MembershipSegmenter segmenter(p);
  segmentation::Segmentation out;
  for (auto _ : state) {
    segmenter.segment(positions, memberships, {640, 512}, out);
    benchmark::DoNotOptimize(out.labels.data);
  }
}
BENCHMARK(BM_Segment1500)->ArgName("grid")->Arg(1)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

// The cost of a class set's size (the default grid): memberships of 2, 3 (the method's), 4 and
// 8 classes.
void BM_Segment1500Classes(benchmark::State& state) {
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(positions, memberships, static_cast<int>(state.range(0)));
  segmentation::MembershipSegmenter segmenter;
  segmentation::Segmentation out;
  for (auto _ : state) {
    segmenter.segment(positions, memberships, {640, 512}, out);
    benchmark::DoNotOptimize(out.labels.data);
  }
}
BENCHMARK(BM_Segment1500Classes)
    ->ArgName("classes")
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond);

void BM_SegmentDirect1500(benchmark::State& state) {
  std::vector<cv::Point2f> positions;
  cv::Mat memberships;
  plantedFeatures(positions, memberships);
  segmentation::Segmentation out;
  for (auto _ : state) {
    segmentation::MembershipSegmenter::segmentDirect(positions, memberships, {640, 512},
                                                     segmentation::SegmentationParams(), out);
    benchmark::DoNotOptimize(out.labels.data);
  }
}
BENCHMARK(BM_SegmentDirect1500)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_TerrainFrame(benchmark::State& state, const std::string& file) {
  pipeline::TerrainPipeline pipeline(shippedModel(file));
  pipeline::FrameResult result;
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
