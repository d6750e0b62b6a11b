// `ir_terrain compare`: the method's detector comparison for an image pair, U-SURF beside
// OpenCV's ORB and SIFT.
#include <chrono>
#include <cstdio>
#include <functional>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "feature_options.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/opencv_support.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/evaluation/detector_evaluation.h"

namespace ir_terrain::tools {

namespace {

struct Detected {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

struct Row {
  std::string name;
  int features1 = 0, features2 = 0, matches = 0, inliers = 0;
  double ratio = 0, repeatability = -1, precision = -1, ms = 0;
};

cv::Mat readGray(const std::string& path) {
  cv::Mat image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (image.empty()) throw common::InvalidInput(path + ": missing or not a readable image");
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2GRAY);
  return image;
}

cv::Mat to8bit(const cv::Mat& image) {
  if (image.depth() == CV_8U) return image;
  double lo, hi;
  cv::minMaxLoc(image, &lo, &hi);
  cv::Mat out;
  image.convertTo(out, CV_8U, 255.0 / std::max(1.0, hi - lo), -lo * 255.0 / std::max(1.0, hi - lo));
  return out;
}

// Binary descriptors: nearest neighbour in Hamming distance with the same rules as
// matchDescriptors (threshold, optional ratio test).
std::vector<cv::DMatch> matchHamming(const cv::Mat& d1, const cv::Mat& d2, float max_distance,
                                     float ratio) {
  std::vector<cv::DMatch> out;
  if (d1.empty() || d2.empty()) return out;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(d1, d2, knn, 2);
  for (const auto& m : knn) {
    if (m.empty() || m[0].distance > max_distance) continue;
    if (ratio > 0 && ratio < 1 && m.size() > 1 && !(m[0].distance < ratio * m[1].distance))
      continue;
    out.push_back(m[0]);
  }
  return out;
}

}  // namespace

int runCompare(const Arguments& args) {
  ArgumentParser p(
      "compare",
      "Detector comparison for an image pair, as in the method's table: features\n"
      "detected in each image, descriptor matches, inliers of a fundamental matrix\n"
      "found by RANSAC, and inliers / mean detected; with --H, repeatability (2.5 px)\n"
      "and matching precision (3 px). U-SURF-36 and U-SURF-64 beside OpenCV's ORB\n"
      "and SIFT (1500 features each; SIFT only with OpenCV 4.4 or later).");
  p.addOption("img1", "first image", "");
  p.addOption("img2", "second image", "");
  p.addOption("H", "ground-truth homography img1 -> img2 (FileStorage matrix or 3x3 text)", "",
              true);
  p.addOption("ratio", "ratio test for the matches (0 = plain nearest neighbour)", "0.8");
  p.addOption("max-distance",
              "U-SURF and SIFT: largest L2 descriptor distance of a match (inf = none)", "inf");
  p.addOption("orb-max-distance", "ORB: largest Hamming distance of a match", "256");
  p.addOption("ransac-threshold", "RANSAC: largest epipolar distance of an inlier, px", "1.0");
  p.addOption("orb-features", "features ORB and SIFT keep", "1500");
  features::USurfParams
      defaults;  // plain mode at the threshold that gives about 1500 points on graf1
  defaults.selection.enabled = false;
  addFeatureOptions(p, defaults);
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }
  const cv::Mat img1 = readGray(p.get("img1")), img2 = readGray(p.get("img2"));
  const float ratio = static_cast<float>(p.getDouble("ratio"));
  if (ratio < 0 || ratio > 1)
    throw UsageError("ir_terrain compare: --ratio = " + p.get("ratio") + ": must be in [0, 1]");
  const float max_distance = p.get("max-distance") == "inf"
                                 ? std::numeric_limits<float>::infinity()
                                 : static_cast<float>(p.getDouble("max-distance"));
  const float orb_max = static_cast<float>(p.getDouble("orb-max-distance"));
  const double ransac_px = p.getDouble("ransac-threshold");
  const int n_features = p.getInt("orb-features");
  if (n_features < 1) throw UsageError("ir_terrain compare: --orb-features must be >= 1");
  const bool with_h = p.has("H");
  const cv::Matx33d H =
      with_h ? offline::evaluation::loadHomography(p.get("H")) : cv::Matx33d::eye();

  features::USurfParams usurf36 = readFeatureOptions(p);
  features::USurfParams usurf64 = usurf36;
  usurf64.descriptor.subregions = 4;
  usurf36.descriptor.subregions = 3;

  using DetectFn = std::function<Detected(const cv::Mat&)>;
  auto usurfFn = [](const features::USurfParams& params) {
    return [params](const cv::Mat& image) {
      features::USurf usurf(params);
      Detected d;
      usurf.detectAndDescribe(image, d.keypoints, d.descriptors);
      return d;
    };
  };
  auto opencvFn = [](cv::Ptr<cv::Feature2D> f) {
    return [f](const cv::Mat& image) {
      Detected d;
      f->detectAndCompute(to8bit(image), cv::noArray(), d.keypoints, d.descriptors);
      return d;
    };
  };
  const std::vector<std::pair<std::string, DetectFn>> detectors = {
    {"U-SURF-36", usurfFn(usurf36)},
    {"U-SURF-64", usurfFn(usurf64)},
    {"ORB", opencvFn(cv::ORB::create(n_features))},
#if IR_TERRAIN_HAVE_SIFT
    {"SIFT", opencvFn(cv::SIFT::create(n_features))},
#endif
  };

  std::vector<Row> rows;
  for (const auto& [name, detect] : detectors) {
    Row row;
    row.name = name;
    const auto start = std::chrono::steady_clock::now();
    const Detected a = detect(img1), b = detect(img2);
    row.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                 .count() /
             2;
    row.features1 = static_cast<int>(a.keypoints.size());
    row.features2 = static_cast<int>(b.keypoints.size());
    const std::vector<cv::DMatch> matches =
        name == "ORB" ? matchHamming(a.descriptors, b.descriptors, orb_max, ratio)
                      : offline::evaluation::matchDescriptors(a.descriptors, b.descriptors,
                                                              max_distance, ratio);
    row.matches = static_cast<int>(matches.size());
    if (matches.size() >= 8) {
      std::vector<cv::Point2f> p1, p2;
      for (const auto& m : matches) {
        p1.push_back(a.keypoints[m.queryIdx].pt);
        p2.push_back(b.keypoints[m.trainIdx].pt);
      }
      std::vector<uchar> mask;
      cv::setRNGSeed(1);  // RANSAC samples from OpenCV's RNG: same pair, same table
      const cv::Mat F = cv::findFundamentalMat(p1, p2, cv::FM_RANSAC, ransac_px, 0.99, mask);
      if (!F.empty()) row.inliers = cv::countNonZero(mask);
    }
    row.ratio = row.inliers / (0.5 * (row.features1 + row.features2) + 1e-12);
    if (with_h) {
      row.repeatability = offline::evaluation::repeatability(a.keypoints, b.keypoints, H,
                                                             img1.size(), img2.size(), 2.5)
                              .repeatability;
      row.precision =
          offline::evaluation::matchingPrecision(a.keypoints, b.keypoints, matches, H, 3.0)
              .precision;
    }
    rows.push_back(row);
  }

  std::printf("%-10s %9s %9s %8s %8s %7s", "detector", "features1", "features2", "matches",
              "inliers", "ratio");
  if (with_h) std::printf(" %7s %9s", "repeat.", "precision");
  std::printf(" %9s\n", "ms/image");
  for (const Row& r : rows) {
    std::printf("%-10s %9d %9d %8d %8d %7.3f", r.name.c_str(), r.features1, r.features2, r.matches,
                r.inliers, r.ratio);
    if (with_h) std::printf(" %7.3f %9.3f", r.repeatability, r.precision);
    std::printf(" %9.1f\n", r.ms);
  }
  std::printf(
      "ratio = RANSAC inliers of F / mean features detected; ms/image = detect and "
      "describe, wall clock, one run (see ir_terrain_bench for timings)\n");
  return 0;
}

}  // namespace ir_terrain::tools
