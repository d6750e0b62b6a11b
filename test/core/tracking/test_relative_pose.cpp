#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/opencv_support.h"
#include "ir_terrain/tracking/relative_pose.h"

namespace ir_terrain::tracking {
namespace {

using common::kDeg;

common::CameraIntrinsics roverCamera() {
  common::CameraIntrinsics k;
  k.width = 640;
  k.height = 512;
  k.fx = k.fy = 686.0;
  k.cx = 319.5;
  k.cy = 255.5;
  return k;
}

// A planted two-view scene in camera-1 coordinates: the camera is 1.6 m above flat ground and
// pitched 7 deg down; ground points 3-40 m ahead, trees (vertical clusters) 10-30 m ahead.
struct Scene {
  std::vector<cv::Point2f> pts1, pts2;
  std::vector<std::uint8_t> on_ground;  // 1 for a ground point (grass, road), 0 for trees
  std::vector<bool> is_inlier;          // planted correspondence (not a random outlier)
  std::vector<Eigen::Vector3d> X1;      // planted point (camera 1), valid where is_inlier
  Eigen::Matrix3d R;                    // camera2_T_camera1
  Eigen::Vector3d t;                    // metric
  int num_outliers = 0;
};

struct SceneSpec {
  int ground = 300;
  int trees = 100;
  double outlier_fraction = 0.15;
  double noise_px = 0.3;
  Eigen::Vector3d centre2_level = {0.01, 0.0, 0.13};  // camera 2's centre, level frame (m)
  double yaw_deg = 0.5;
  double pitch_deg = 0.2;
  unsigned seed = 7;
};

Scene plantScene(const SceneSpec& spec) {
  const common::CameraIntrinsics K = roverCamera();
  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, spec.noise_px);
  const double tilt = 7.0 * kDeg;
  // Level frame (x right, y down, z forward horizontal) -> camera 1 (pitched down by tilt).
  Eigen::Matrix3d R_cl;
  R_cl << 1, 0, 0, 0, std::cos(tilt), -std::sin(tilt), 0, std::sin(tilt), std::cos(tilt);
  Scene s;
  // Camera 2: yaw about camera y, pitch about camera x, centre C2 (camera-1 coordinates).
  s.R = (Eigen::AngleAxisd(spec.pitch_deg * kDeg, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(spec.yaw_deg * kDeg, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
  const Eigen::Vector3d C2 = R_cl * spec.centre2_level;
  s.t = -s.R * C2;

  auto add = [&](const Eigen::Vector3d& level, int label) {
    const Eigen::Vector3d X1 = R_cl * level;
    const Eigen::Vector3d X2 = s.R * X1 + s.t;
    Eigen::Vector2d a, b;
    if (!K.project(X1, &a) || !K.project(X2, &b)) return false;
    const auto inside = [&](const Eigen::Vector2d& p) {
      return p.x() >= 0 && p.y() >= 0 && p.x() <= K.width - 1 && p.y() <= K.height - 1;
    };
    if (!inside(a) || !inside(b)) return false;
    s.pts1.emplace_back(a.x() + noise(rng), a.y() + noise(rng));
    s.pts2.emplace_back(b.x() + noise(rng), b.y() + noise(rng));
    s.on_ground.push_back(label != 2);
    s.is_inlier.push_back(true);
    s.X1.push_back(X1);
    return true;
  };
  for (int placed = 0; placed < spec.ground;) {
    const double z = 3.0 + 37.0 * uni(rng);
    const double x = (uni(rng) - 0.5) * 1.2 * z;
    if (add({x, 1.6, z}, uni(rng) < 0.5 ? 1 : 3)) ++placed;
  }
  std::vector<Eigen::Vector2d> trunks;
  for (int i = 0; i < 8; ++i) {
    const double z = 10.0 + 20.0 * uni(rng);
    trunks.emplace_back((uni(rng) - 0.5) * 0.8 * z, z);
  }
  for (int placed = 0; placed < spec.trees;) {
    const Eigen::Vector2d& tr = trunks[placed % trunks.size()];
    const double height = 6.0 * uni(rng);
    if (add({tr.x() + (uni(rng) - 0.5), 1.6 - height, tr.y() + (uni(rng) - 0.5)}, 2)) ++placed;
  }
  const int planted = static_cast<int>(s.pts1.size());
  s.num_outliers =
      static_cast<int>(std::lround(spec.outlier_fraction * planted / (1 - spec.outlier_fraction)));
  for (int i = 0; i < s.num_outliers; ++i) {
    s.pts1.emplace_back(uni(rng) * (K.width - 1), uni(rng) * (K.height - 1));
    s.pts2.emplace_back(uni(rng) * (K.width - 1), uni(rng) * (K.height - 1));
    s.on_ground.push_back((1 + static_cast<int>(uni(rng) * 3) % 3) != 2);
    s.is_inlier.push_back(false);
    s.X1.emplace_back(Eigen::Vector3d::Zero());
  }
  // Shuffle so that the estimators see no ordering.
  std::vector<int> order(s.pts1.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  Scene shuffled = s;
  for (size_t i = 0; i < order.size(); ++i) {
    shuffled.pts1[i] = s.pts1[order[i]];
    shuffled.pts2[i] = s.pts2[order[i]];
    shuffled.on_ground[i] = s.on_ground[order[i]];
    shuffled.is_inlier[i] = s.is_inlier[order[i]];
    shuffled.X1[i] = s.X1[order[i]];
  }
  return shuffled;
}

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

double sampsonPx(const cv::Matx33d& F, const cv::Point2f& p1, const cv::Point2f& p2) {
  const cv::Vec3d x1(p1.x, p1.y, 1), x2(p2.x, p2.y, 1);
  const cv::Vec3d Fx1 = F * x1, Ftx2 = F.t() * x2;
  const double e = x2.dot(Fx1);
  return std::abs(e) /
         std::sqrt(Fx1[0] * Fx1[0] + Fx1[1] * Fx1[1] + Ftx2[0] * Ftx2[0] + Ftx2[1] * Ftx2[1]);
}

struct Figures {
  int inliers = 0, true_inliers_found = 0, outliers_rejected = 0;
  double rot_err_deg = 0, t_err_deg = 0, mean_sampson_px = 0, median_depth_err = 0,
         median_depth_err_near = 0, scale_err = 0;
};

Figures measure(const Scene& s, const RelativePose& pose) {
  Figures f;
  f.inliers = pose.inliers;
  double sampson = 0;
  int planted_inliers = 0;
  for (size_t i = 0; i < s.pts1.size(); ++i) {
    if (s.is_inlier[i]) {
      ++planted_inliers;
      if (pose.inlier_mask[i]) ++f.true_inliers_found;
    } else if (!pose.inlier_mask[i]) {
      ++f.outliers_rejected;
    }
    if (pose.inlier_mask[i]) sampson += sampsonPx(pose.F, s.pts1[i], s.pts2[i]);
  }
  f.mean_sampson_px = sampson / std::max(1, pose.inliers);
  f.rot_err_deg = rotationErrorDeg(pose.R, s.R);
  f.t_err_deg = angleDeg(pose.t_unit, s.t);
  std::vector<double> err, err_near;
  const double baseline = s.t.norm();
  for (size_t j = 0; j < pose.points1.size(); ++j) {
    const int i = pose.point_match_index[j];
    if (!s.is_inlier[i]) continue;
    const double e = std::abs(pose.points1[j].z() * baseline - s.X1[i].z()) / s.X1[i].z();
    err.push_back(e);
    if (s.X1[i].z() < 8.0) err_near.push_back(e);
  }
  auto med = [](std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  f.median_depth_err = med(err);
  f.median_depth_err_near = med(err_near);
  f.scale_err = std::abs(pose.scale - baseline) / baseline;
  (void)planted_inliers;
  return f;
}

int plantedInliers(const Scene& s) {
  return static_cast<int>(std::count(s.is_inlier.begin(), s.is_inlier.end(), true));
}

void print(const std::string& name, const Scene& s, const RelativePose& pose, const Figures& f) {
  std::printf(
      "[%s] valid=%d F-inliers=%d inliers=%d (true found %d/%d, outliers rejected %d/%d) rot=%.4f "
      "deg "
      "t=%.3f deg sampson=%.3f px depth err median=%.3f (z<8 m: %.3f) scale=%.4f m "
      "(err %.2f%%, %d pts)\n",
      name.c_str(), pose.valid, pose.f_inliers, f.inliers, f.true_inliers_found, plantedInliers(s),
      f.outliers_rejected, s.num_outliers, f.rot_err_deg, f.t_err_deg, f.mean_sampson_px,
      f.median_depth_err, f.median_depth_err_near, pose.scale, 100 * f.scale_err,
      pose.scale_points);
}

TEST(RelativePose, PlantedDriveScene) {
  const Scene s = plantScene(SceneSpec());
  const RelativePoseEstimator estimator{RelativePoseParams()};
  const RelativePose pose = estimator.estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  ASSERT_TRUE(pose.valid) << pose.failure;
  EXPECT_EQ(pose.failure, "");
  const Figures f = measure(s, pose);
  print("usac_magsac", s, pose, f);
  EXPECT_LT(f.mean_sampson_px, 0.5);
  EXPECT_LT(f.rot_err_deg, 0.1);
  EXPECT_LT(f.t_err_deg, 2.0);
  EXPECT_GT(f.outliers_rejected, 0.9 * s.num_outliers);
  EXPECT_GE(f.true_inliers_found, 0.9 * plantedInliers(s));
  EXPECT_LT(f.median_depth_err_near, 0.05);
  ASSERT_TRUE(std::isfinite(pose.scale));
  EXPECT_LT(f.scale_err, 0.05);
  EXPECT_GE(pose.scale_points, RelativePoseEstimator::kMinScalePoints);
  EXPECT_NEAR((pose.t_metric - s.t).norm(), 0.0, 0.1 * s.t.norm());
  // The estimated ground normal is the camera's +y axis tilted by the planted 7 deg.
  EXPECT_LT(angleDeg(pose.ground_normal, {0, std::cos(7 * kDeg), std::sin(7 * kDeg)}), 1.0);
  // Forward motion: camera 1's centre is behind camera 2.
  EXPECT_LT(pose.t_unit.z(), -0.95);
  ASSERT_EQ(pose.points1.size(), pose.point_match_index.size());
  for (const Eigen::Vector3d& p : pose.points1) {
    EXPECT_GT(p.z(), 0.0);
    EXPECT_GT((pose.R * p + pose.t_unit).z(), 0.0);
  }
}

TEST(RelativePose, EstimatorsAgreeOnPlantedScene) {
  const Scene s = plantScene(SceneSpec());
  for (const std::string name : {"ransac", "usac_magsac", "usac_default"}) {
    RelativePoseParams params;
    params.estimator = robustEstimatorFromString(name);
    const RelativePose pose =
        RelativePoseEstimator(params).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
    ASSERT_TRUE(pose.valid) << name << ": " << pose.failure;
    const Figures f = measure(s, pose);
    print(name, s, pose, f);
    EXPECT_GE(f.true_inliers_found, 0.9 * plantedInliers(s)) << name;
    EXPECT_GT(f.outliers_rejected, 0.9 * s.num_outliers) << name;
    EXPECT_LT(f.rot_err_deg, 0.1) << name;
    EXPECT_LT(f.t_err_deg, 2.0) << name;
  }
}

TEST(RelativePose, UsacFallsBackToRansacWhereOpenCvHasNone) {
  // Built against OpenCV >= 4.5 without IR_TERRAIN_OPENCV_FALLBACKS: each runs as asked; with
  // them (the arm64 build) or before 4.5: RANSAC.
  for (const RobustEstimator e :
       {RobustEstimator::kRansac, RobustEstimator::kUsacMagsac, RobustEstimator::kUsacDefault}) {
    EXPECT_EQ(estimatorAvailable(e), common::kHaveUsac ? e : RobustEstimator::kRansac)
        << toString(e);
  }
  std::printf("OpenCV %s: USAC %s\n", CV_VERSION, common::kHaveUsac ? "used" : "not used (RANSAC)");
  // The fallback gives the same pose as RANSAC asked for by name.
  const Scene s = plantScene(SceneSpec());
  RelativePoseParams ransac, magsac;
  ransac.estimator = RobustEstimator::kRansac;
  magsac.estimator = RobustEstimator::kUsacMagsac;
  const RelativePose a =
      RelativePoseEstimator(ransac).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  const RelativePose b =
      RelativePoseEstimator(magsac).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(a.inlier_mask == b.inlier_mask, !common::kHaveUsac)
      << "USAC and RANSAC keep other inliers on this scene: the fallback is told apart by them";
}

TEST(RelativePose, RepeatsAndLeavesTheCallersRngAlone) {
  const Scene s = plantScene(SceneSpec());
  const RelativePoseEstimator estimator{RelativePoseParams()};
  cv::theRNG() = cv::RNG(12345);
  const RelativePose a = estimator.estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  const uint64 state_after = cv::theRNG().state;
  EXPECT_EQ(state_after, cv::RNG(12345).state);
  const RelativePose b = estimator.estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  EXPECT_EQ(a.inlier_mask, b.inlier_mask);
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.scale, b.scale);
}

TEST(RelativePose, NoMotion) {
  const Scene s = plantScene(SceneSpec());
  const RelativePose pose = RelativePoseEstimator(RelativePoseParams())
                                .estimate(s.pts1, s.pts1, s.on_ground, roverCamera());
  EXPECT_FALSE(pose.valid);
  EXPECT_EQ(pose.failure, "no motion");
  EXPECT_TRUE(std::isnan(pose.scale));
  EXPECT_EQ(pose.t_metric, Eigen::Vector3d::Zero());
}

TEST(RelativePose, TooFewMatches) {
  const Scene s = plantScene(SceneSpec());
  const std::vector<cv::Point2f> p1(s.pts1.begin(), s.pts1.begin() + 5);
  const std::vector<cv::Point2f> p2(s.pts2.begin(), s.pts2.begin() + 5);
  const RelativePose pose =
      RelativePoseEstimator(RelativePoseParams()).estimate(p1, p2, {}, roverCamera());
  EXPECT_FALSE(pose.valid);
  EXPECT_EQ(pose.failure, "too few matches");
  const RelativePose empty =
      RelativePoseEstimator(RelativePoseParams()).estimate({}, {}, {}, roverCamera());
  EXPECT_EQ(empty.failure, "too few matches");
}

TEST(RelativePose, TooFewInliers) {
  // 40 planted matches drowned in 200 random ones: fewer than min_inliers = 60 survive.
  SceneSpec spec;
  spec.ground = 30;
  spec.trees = 10;
  spec.outlier_fraction = 200.0 / 240.0;
  const Scene s = plantScene(spec);
  RelativePoseParams params;
  params.min_inliers = 60;
  const RelativePose pose =
      RelativePoseEstimator(params).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  EXPECT_FALSE(pose.valid);
  EXPECT_EQ(pose.failure, "too few inliers");
}

void expectFinite(const RelativePose& pose) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(std::isfinite(pose.F(r, c)));
      EXPECT_TRUE(std::isfinite(pose.E(r, c)));
    }
  }
  EXPECT_TRUE(pose.R.allFinite());
  EXPECT_TRUE(pose.t_unit.allFinite());
  EXPECT_TRUE(pose.t_metric.allFinite());
  for (const Eigen::Vector3d& p : pose.points1) EXPECT_TRUE(p.allFinite());
}

TEST(RelativePose, PureRotationIsDegenerate) {
  for (const std::string name : {"ransac", "usac_magsac", "usac_default"}) {
    SceneSpec spec;
    spec.centre2_level = Eigen::Vector3d::Zero();
    spec.yaw_deg = 1.0;
    spec.pitch_deg = 0.4;
    const Scene s = plantScene(spec);
    RelativePoseParams params;
    params.estimator = robustEstimatorFromString(name);
    const RelativePose pose =
        RelativePoseEstimator(params).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
    EXPECT_FALSE(pose.valid) << name;
    EXPECT_EQ(pose.failure, "degenerate") << name;
    expectFinite(pose);
    EXPECT_TRUE(std::isnan(pose.scale));
    EXPECT_EQ(pose.t_metric, Eigen::Vector3d::Zero());
    if (pose.failure == "degenerate" && !pose.inlier_mask.empty()) {
      std::printf("[pure rotation, %s] rotation error %.4f deg\n", name.c_str(),
                  rotationErrorDeg(pose.R, s.R));
    }
  }
}

TEST(RelativePose, NoScaleWithoutGroundLabels) {
  const Scene s = plantScene(SceneSpec());
  const RelativePoseEstimator estimator{RelativePoseParams()};
  const RelativePose unlabelled = estimator.estimate(s.pts1, s.pts2, {}, roverCamera());
  ASSERT_TRUE(unlabelled.valid);
  EXPECT_TRUE(std::isnan(unlabelled.scale));
  EXPECT_EQ(unlabelled.t_metric, Eigen::Vector3d::Zero());
  // Everything labelled trees: no ground points.
  const std::vector<std::uint8_t> trees(s.pts1.size(), 0);
  const RelativePose no_ground = estimator.estimate(s.pts1, s.pts2, trees, roverCamera());
  ASSERT_TRUE(no_ground.valid);
  EXPECT_TRUE(std::isnan(no_ground.scale));
  // Trees labelled as ground: the plane fit must not accept them as the ground.
  std::vector<std::uint8_t> swapped = s.on_ground;
  for (std::uint8_t& g : swapped) g = !g;
  const RelativePose wrong = estimator.estimate(s.pts1, s.pts2, swapped, roverCamera());
  ASSERT_TRUE(wrong.valid);
  EXPECT_TRUE(std::isnan(wrong.scale)) << wrong.scale;
}

TEST(RelativePose, ScaleFollowsCameraHeight) {
  const Scene s = plantScene(SceneSpec());
  RelativePoseParams params;
  params.camera_height_m = 3.2;  // the world is assumed twice as large
  const RelativePose pose =
      RelativePoseEstimator(params).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  ASSERT_TRUE(pose.valid);
  EXPECT_NEAR(pose.scale, 2 * s.t.norm(), 0.1 * s.t.norm());
}

TEST(RelativePose, InvalidInput) {
  const RelativePoseEstimator estimator{RelativePoseParams()};
  const std::vector<cv::Point2f> a(20, {1, 1}), b(19, {1, 1});
  EXPECT_THROW(estimator.estimate(a, b, {}, roverCamera()), common::InvalidInput);
  EXPECT_THROW(estimator.estimate(a, a, std::vector<std::uint8_t>(3, 1), roverCamera()),
               common::InvalidInput);
  std::vector<cv::Point2f> nan = a;
  nan[4].x = std::nanf("");
  EXPECT_THROW(estimator.estimate(nan, a, {}, roverCamera()), common::InvalidInput);
  common::CameraIntrinsics bad = roverCamera();
  bad.fx = 0;
  EXPECT_THROW(estimator.estimate(a, a, {}, bad), common::InvalidParameter);
}

void expectInvalid(const RelativePoseParams& params, const std::string& field) {
  try {
    RelativePoseEstimator estimator(params);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(RelativePose, InvalidParameters) {
  try {
    robustEstimatorFromString("lmeds");
    ADD_FAILURE() << "no exception for estimator";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("estimator"), std::string::npos) << e.what();
  }
  RelativePoseParams p;
  p.ransac_threshold_px = 0;
  expectInvalid(p, "ransac_threshold_px");
  p = {};
  p.confidence = 1.0;
  expectInvalid(p, "confidence");
  p = {};
  p.max_iterations = 0;
  expectInvalid(p, "max_iterations");
  p = {};
  p.min_inliers = 7;
  expectInvalid(p, "min_inliers");
  p = {};
  p.min_median_parallax_px = -1;
  expectInvalid(p, "min_median_parallax_px");
  p = {};
  p.camera_height_m = std::nan("");
  expectInvalid(p, "camera_height_m");
  EXPECT_NO_THROW(RelativePoseParams().validate());
  // The edges of the documented ranges are accepted, and an estimator made with them works: it
  // recovers the planted scene.
  p = {};
  p.min_inliers = 8;
  p.min_median_parallax_px = 0;
  p.max_iterations = 1000000;
  p.confidence = 0.999999;
  EXPECT_NO_THROW(p.validate());
  const Scene s = plantScene(SceneSpec());
  const RelativePose pose =
      RelativePoseEstimator(p).estimate(s.pts1, s.pts2, s.on_ground, roverCamera());
  ASSERT_TRUE(pose.valid) << pose.failure;
  const Figures f = measure(s, pose);
  EXPECT_LT(f.rot_err_deg, 0.1);
  EXPECT_LT(f.t_err_deg, 2.0);
}

}  // namespace
}  // namespace ir_terrain::tracking
