// Benchmarks of the core library (Google Benchmark). Single-threaded: OpenCV threads are disabled
// in main(). Data: the OpenCV graffiti image graf1.png, searched in $IR_TERRAIN_DATA_DIR, then in
// /usr/share/doc/opencv-doc/examples/data (package opencv-doc).
//
// Adding cases: write a function `void BM_Name(benchmark::State&, <args>)` and register it in
// registerFeatureBenchmarks() or a new registerXxxBenchmarks() called from main().
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/opencv_support.h"
#include "ir_terrain/features/usurf.h"

namespace {

// ---------------------------------------------------------------- data helpers

/// Directory holding the benchmark images, or "" if none is found.
std::string findDataDir() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("IR_TERRAIN_DATA_DIR")) candidates.emplace_back(env);
  candidates.emplace_back("/usr/share/doc/opencv-doc/examples/data");
  for (const std::string& dir : candidates) {
    if (!cv::imread(dir + "/graf1.png", cv::IMREAD_GRAYSCALE).empty()) return dir;
  }
  return "";
}

/// graf1.png as CV_8UC1, loaded once; empty if missing.
const cv::Mat& graf1Gray() {
  static const cv::Mat image = [] {
    const std::string dir = findDataDir();
    return dir.empty() ? cv::Mat() : cv::imread(dir + "/graf1.png", cv::IMREAD_GRAYSCALE);
  }();
  return image;
}

bool requireImage(benchmark::State& state, const cv::Mat& image) {
  if (image.empty()) {
    state.SkipWithError("graf1.png not found (set IR_TERRAIN_DATA_DIR or install opencv-doc)");
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- features

ir_terrain::features::USurfParams graffitiParams(int subregions) {
  ir_terrain::features::USurfParams
      p;  // defaults: threshold for ~1500 points on graf1, plain selection
  p.selection.enabled = false;
  p.descriptor.subregions = subregions;
  return p;
}

void BM_USurf_DetectDescribe(benchmark::State& state, int subregions) {
  const cv::Mat& image = graf1Gray();
  if (!requireImage(state, image)) return;
  ir_terrain::features::USurf usurf(graffitiParams(subregions));
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  for (auto _ : state) {
    usurf.detectAndDescribe(image, keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}

void BM_USurf_Detect(benchmark::State& state) {
  const cv::Mat& image = graf1Gray();
  if (!requireImage(state, image)) return;
  ir_terrain::features::USurf usurf(graffitiParams(3));
  std::vector<cv::KeyPoint> keypoints;
  for (auto _ : state) {
    usurf.detect(image, keypoints);
    benchmark::DoNotOptimize(keypoints.data());
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}

void BM_USurf_Describe(benchmark::State& state, int subregions) {
  const cv::Mat& image = graf1Gray();
  if (!requireImage(state, image)) return;
  ir_terrain::features::USurf usurf(graffitiParams(subregions));
  std::vector<cv::KeyPoint> keypoints;
  usurf.detect(image, keypoints);
  ir_terrain::features::USurfDescriptor descriptor(usurf.params().descriptor);
  cv::Mat descriptors;
  for (auto _ : state) {
    descriptor.describe(usurf.integralImage(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}

void BM_OrbDetectCompute(benchmark::State& state, int nfeatures) {
  const cv::Mat& image = graf1Gray();
  if (!requireImage(state, image)) return;
  cv::Ptr<cv::ORB> orb = cv::ORB::create(nfeatures);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  for (auto _ : state) {
    orb->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}

#if IR_TERRAIN_HAVE_SIFT
void BM_Sift(benchmark::State& state, int nfeatures) {
  const cv::Mat& image = graf1Gray();
  if (!requireImage(state, image)) return;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(nfeatures);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  for (auto _ : state) {
    sift->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(keypoints.size());
}
#endif

void registerFeatureBenchmarks() {
  auto ms = [](benchmark::internal::Benchmark* b) { b->Unit(benchmark::kMillisecond); };
  ms(benchmark::RegisterBenchmark("BM_USurf36_DetectDescribe/graf1", BM_USurf_DetectDescribe, 3));
  ms(benchmark::RegisterBenchmark("BM_USurf64_DetectDescribe/graf1", BM_USurf_DetectDescribe, 4));
  ms(benchmark::RegisterBenchmark("BM_USurf_Detect/graf1", BM_USurf_Detect));
  ms(benchmark::RegisterBenchmark("BM_USurf36_Describe/graf1", BM_USurf_Describe, 3));
  ms(benchmark::RegisterBenchmark("BM_USurf64_Describe/graf1", BM_USurf_Describe, 4));
  ms(benchmark::RegisterBenchmark("BM_OrbDetectCompute1500/graf1", BM_OrbDetectCompute, 1500));
#if IR_TERRAIN_HAVE_SIFT
  ms(benchmark::RegisterBenchmark("BM_Sift1500/graf1", BM_Sift, 1500));
#endif
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  registerFeatureBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  if (graf1Gray().empty())
    std::fprintf(stderr, "warning: graf1.png not found, image benchmarks will be skipped\n");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
