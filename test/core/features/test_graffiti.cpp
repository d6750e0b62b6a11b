// Accuracy on the graffiti pair graf1 / graf3 with the ground-truth homography H1to3p.xml
// (OpenCV sample data, package opencv-doc). Data directory: $IR_TERRAIN_TEST_DATA_DIR, else
// /usr/share/doc/opencv-doc/examples/data. The test fails with a clear message if missing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/evaluation/detector_evaluation.h"

namespace ir_terrain::features {
namespace {

std::string graffitiDir() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("IR_TERRAIN_TEST_DATA_DIR")) dirs.emplace_back(env);
  dirs.emplace_back("/usr/share/doc/opencv-doc/examples/data");
  for (const std::string& d : dirs)
    if (std::ifstream(d + "/graf1.png") && std::ifstream(d + "/graf3.png") &&
        std::ifstream(d + "/H1to3p.xml"))
      return d;
  return "";
}

struct GraffitiResult {
  size_t points1 = 0, points2 = 0;
  offline::evaluation::RepeatabilityResult repeatability;
  offline::evaluation::PrecisionResult precision;
};

GraffitiResult evaluate(int subregions) {
  const std::string dir = graffitiDir();
  const cv::Mat a = cv::imread(dir + "/graf1.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat b = cv::imread(dir + "/graf3.png", cv::IMREAD_GRAYSCALE);
  const cv::Matx33d H = offline::evaluation::loadHomography(dir + "/H1to3p.xml");
  USurfParams p;  // upright, 4 octaves, default threshold 0.00165 = about 1500 points on graf1
  p.selection.enabled = false;
  p.descriptor.subregions = subregions;
  USurf usurf(p);
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  usurf.detectAndDescribe(a, k1, d1);
  usurf.detectAndDescribe(b, k2, d2);
  GraffitiResult r;
  r.points1 = k1.size();
  r.points2 = k2.size();
  r.repeatability = offline::evaluation::repeatability(k1, k2, H, a.size(), b.size(), 2.5);
  r.precision = offline::evaluation::matchingPrecision(
      k1, k2, offline::evaluation::matchDescriptors(d1, d2, 1e9f, 0.8f), H, 3.0);
  return r;
}

class Graffiti : public testing::Test {
 protected:
  void SetUp() override {
    if (graffitiDir().empty())
      FAIL() << "graffiti data (graf1.png, graf3.png, H1to3p.xml) not found in "
                "$IR_TERRAIN_TEST_DATA_DIR or "
                "/usr/share/doc/opencv-doc/examples/data: install the Debian package opencv-doc";
  }
};

TEST_F(Graffiti, RepeatabilityAndPrecision36) {
  const GraffitiResult r = evaluate(3);
  RecordProperty("points1", static_cast<int>(r.points1));
  std::printf(
      "graf1/graf3 U-SURF-36: points %zu / %zu, repeatability %.3f (%d of %d/%d), precision %.3f "
      "(%d/%d)\n",
      r.points1, r.points2, r.repeatability.repeatability, r.repeatability.correspondences,
      r.repeatability.points1_in_overlap, r.repeatability.points2_in_overlap, r.precision.precision,
      r.precision.correct, r.precision.matches);
  EXPECT_NEAR(static_cast<double>(r.points1), 1500.0, 150.0);
  // The goals (the original SURF library's own 36-value figures); measured 0.428 and
  // 0.617 (doc/benchmarks.md).
  EXPECT_GE(r.repeatability.repeatability, 0.40);
  EXPECT_GE(r.precision.precision, 0.58);
}

TEST_F(Graffiti, Precision64) {
  const GraffitiResult r = evaluate(4);
  std::printf("graf1/graf3 U-SURF-64: precision %.3f (%d/%d)\n", r.precision.precision,
              r.precision.correct, r.precision.matches);
  EXPECT_GE(r.precision.precision, 0.62);  // measured 0.665
}

}  // namespace
}  // namespace ir_terrain::features
