// Two-view geometry between consecutive frames of the monocular camera: fundamental matrix by
// robust estimation, essential matrix, relative pose (R, unit t), triangulation of the inliers
// and the metric scale of the translation from the known camera height above the ground.
//
// Frames and direction convention. Both cameras use the optical frame (z forward, x right,
// y down). The pose is camera2_T_camera1: a point with coordinates X1 in camera 1 (the earlier
// frame, pts1) has coordinates X2 = R X1 + t in camera 2 (pts2). Hence t is the position of
// camera 1's centre expressed in camera 2, and the centre of camera 2 in camera 1 is -R^T t.
// For a camera driving forward, camera 2 is ahead of camera 1, so t_unit is close to (0, 0, -1).
// R rotates camera-1 coordinates into camera-2 coordinates (camera 2's orientation in camera 1 is
// R^T). F and E follow OpenCV's convention x2^T F x1 = 0 (pixels, homogeneous) and
// y2^T E y1 = 0 (normalised rays y = K^-1 x); on success both are those of the refined pose,
// E ~ [t]x R and F = K^-T E K^-1 (unit Frobenius norm), so that E = K^T F K.
//
// Steps of estimate():
//  1. "too few matches" when there are fewer than max(8, min_inliers) matches; "no motion" when
//     the median image displacement |x2 - x1| of all matches is below min_median_parallax_px.
//  2. F by cv::findFundamentalMat with the chosen robust method (OpenCV's RNG is seeded for the
//     call and restored: the result is the same on every run). No F -> "degenerate"; fewer than
//     min_inliers F-inliers -> "too few inliers"; median displacement of the F-inliers below
//     min_median_parallax_px -> "no motion".
//  3. E = K^T F K, decomposed by cv::decomposeEssentialMat; of the four (R, +-t) the one putting
//     the most F-inliers in front of both cameras and nearer than 50 baselines (cv::recoverPose's
//     check, on least-squares depths) is kept. When none is in front, both rotations are kept as
//     starting points.
//  4. Calibrated refinement. F has 7 degrees of freedom, a calibrated pose 5; with mostly forward
//     motion, ~0.13 m of baseline, a mostly planar scene and far points, the F-decomposition is
//     poor (measured on the planted drive scene: t off by 9 deg in the median, > 90 deg at worst)
//     and a rotation about y trades against a translation along x (bas-relief ambiguity, several
//     minima). So: 160 directions of t over the sphere (Fibonacci) plus the decomposed one, each
//     with its best rotation (Gauss-Newton from the decomposed R), ranked by the MSAC cost of the
//     Sampson distances of all matches; the 5 best are refined over 5 degrees of freedom
//     (Gauss-Newton on the Sampson distances, Cauchy weights of scale ransac_threshold_px,
//     analytic Jacobian) with inlier re-selection (a candidate that starts at the pose and
//     inliers of an earlier one is skipped); the lowest MSAC cost wins. The reported
//     inlier_mask and inliers are those of this model (|Sampson distance| < ransac_threshold_px),
//     fewer than min_inliers -> "too few inliers". Then the cheirality check picks among (R, +-t)
//     and the twisted pair the one putting most inliers in front of both cameras.
//  5. Pure rotation: a rotation-only model (Kabsch fit on the inlier bearings, trimmed) explains
//     the matches up to noise when t is not observable. Its median transfer error over the noise
//     level of the epipolar model (median Sampson distance / 0.674, times 1.177 to compare a 2-D
//     with a 1-D error) below kMinParallaxToNoise -> "degenerate" (measured: ~1.5 for a pure
//     rotation with 0.3 px noise, ~4 for the 0.13 m drive scene). R is still reported then.
//  6. Linear (DLT) triangulation of the inliers, the solution of cv::triangulatePoints, with
//     P1 = K[I|0], P2 = K[R|t]. A point is kept when it lies in front of both cameras and closer
//     than kMaxDepthBaselines baselines.
//     Depth accuracy falls as 1 / parallax: with 0.13 m and 0.3 px noise the median relative
//     depth error is ~4% below 8 m but ~20% over 3-40 m.
//  7. Scale (below). valid = true from here on, even when the scale is NaN.
//
// Scale from the camera height. The translation of two views has no scale; the unit of t_unit
// and points1 is "one baseline". The triangulated inliers labelled grass (1) or road (3) lie on
// the ground plane n^T X1 = d (n the unit normal pointing from camera 1 down to the ground,
// d > 0 the camera's height above it in baselines). For a point on that plane the two views are
// related by the plane-induced homography H = K (R + t n^T / d) K^-1, so the plane is scored in
// the image, where the noise is known (pixels), rather than in 3-D, where the depth error of a
// point grows as 1 / parallax and far points would otherwise dominate:
//  - RANSAC (fixed seed, kPlaneRansacIterations samples) over planes through three triangulated
//    ground points; a point supports a plane when the homography transfers x1 to within
//    2 * ransac_threshold_px of x2 (MSAC cost).
//  - Least-squares refinement of m = n / d on the supporting points: each point contributes
//    y2 x (R y1 + t (m^T y1)) = 0 (y = K^-1 x), which weighs it by its parallax, so points near
//    the epipole (far away, no depth information) hardly count. Three rounds of re-selection.
//  - scale = camera_height_m / d metres per baseline; t_metric = scale * t_unit; scale_points is
//    the number of supporting points.
// The normal is estimated, not assumed: no tilt is hard-coded. The scale is NaN (t_metric zero)
// when:
//  - fewer than kMinScalePoints (20) ground points were triangulated, or fewer than that many
//    support the plane, or less than half of the ground points support it (classifier
//    mistakes, non-planar ground, or the points are not on the ground at all);
//  - the normal is more than kMaxNormalAngleDeg (35 deg) from the camera's +y (down) axis, or
//    the plane is above the camera (the fit latched onto something else, e.g. a wall);
//  - the relative standard deviation of d from the refinement exceeds kMaxScaleRelStd (10%):
//    too little parallax on the ground (e.g. only far ground points, a very short baseline).
// Failure modes not detected: a consistent classifier bias that labels a non-ground plane as
// ground in most points, a sloped road (the height is then measured to the slope), and camera
// height changes (pitching body, suspension) which enter the scale one to one.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "ir_terrain/common/camera_intrinsics.h"

namespace ir_terrain::tracking {

/// Robust estimator of F: cv::FM_RANSAC, cv::USAC_MAGSAC, cv::USAC_DEFAULT.
enum class RobustEstimator { kRansac, kUsacMagsac, kUsacDefault };

/// "ransac", "usac_magsac" or "usac_default": the names of the estimator parameter.
const char* toString(RobustEstimator estimator);
/// The estimator that runs when `requested` is asked for: itself, or RANSAC where OpenCV has no
/// USAC (before 4.5, e.g. ROS Noetic's 4.2; common/opencv_support.h).
RobustEstimator estimatorAvailable(RobustEstimator requested);
/// The inverse of toString; throws InvalidParameter naming the text and the accepted names.
RobustEstimator robustEstimatorFromString(const std::string& text);

struct RelativePoseParams {
  RobustEstimator estimator = RobustEstimator::kUsacMagsac;
  /// Maximum distance of a point from its epipolar line (px) to be an inlier; in (0, 100].
  double ransac_threshold_px = 1.0;
  /// Required confidence of the robust estimation, in (0, 1).
  double confidence = 0.999;
  /// Maximum number of robust iterations, in [1, 1000000].
  int max_iterations = 2000;
  /// Minimum number of F-inliers of a valid pose, >= 8.
  int min_inliers = 30;
  /// Median displacement (raw, then rotation-compensated) below which the motion is "no motion"
  /// resp. "degenerate" (px); finite, >= 0.
  double min_median_parallax_px = 1.0;
  /// Height of the camera centre above the ground (m) that sets the scale; finite, > 0.
  double camera_height_m = 1.6;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

struct RelativePose {
  bool valid = false;
  /// Why valid is false: "too few matches", "too few inliers", "no motion", "degenerate"; ""
  /// when valid.
  std::string failure;
  /// Fundamental matrix, x2^T F x1 = 0 in pixels: the refined calibrated one (rank 2, unit
  /// Frobenius norm) once step 4 ran, else OpenCV's robust estimate; zero if not estimated.
  cv::Matx33d F = cv::Matx33d::zeros();
  /// E = K^T F K; zero if not estimated.
  cv::Matx33d E = cv::Matx33d::zeros();
  /// camera2_T_camera1 rotation: X2 = R X1 + t. Identity if not estimated.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  /// Unit translation of camera2_T_camera1 (camera 1's centre in camera 2, ~(0, 0, -1) for
  /// forward motion); zero when not valid.
  Eigen::Vector3d t_unit = Eigen::Vector3d::Zero();
  /// One entry per match: 1 for inliers of the refined pose (of the robust F before step 4), 0
  /// otherwise; empty if F was not estimated.
  std::vector<uchar> inlier_mask;
  int inliers = 0;
  /// Inliers of the robust F estimate (step 2), for diagnostics.
  int f_inliers = 0;
  /// Triangulated inliers in camera-1 coordinates, in baselines (|t| = 1).
  std::vector<Eigen::Vector3d> points1;
  /// For each entry of points1 the index of its match in pts1 / pts2.
  std::vector<int> point_match_index;
  /// Metres per baseline from the ground plane; NaN when not available.
  double scale = std::numeric_limits<double>::quiet_NaN();
  /// Number of ground points supporting the fitted plane (0 when none was fitted). The plane
  /// fields are reported even when a quality gate then rejected the scale.
  int scale_points = 0;
  /// Estimated ground normal (camera 1, pointing down to the ground) and camera height in
  /// baselines; zero when no plane was fitted.
  Eigen::Vector3d ground_normal = Eigen::Vector3d::Zero();
  double ground_distance = 0.0;
  /// t_unit * scale (m), zero when the scale is NaN.
  Eigen::Vector3d t_metric = Eigen::Vector3d::Zero();
};

class RelativePoseEstimator {
 public:
  /// Ground points required for a scale.
  static constexpr int kMinScalePoints = 20;
  /// Points farther than this (in baselines) are not triangulated.
  static constexpr double kMaxDepthBaselines = 1000.0;
  static constexpr int kPlaneRansacIterations = 300;
  static constexpr double kMaxNormalAngleDeg = 35.0;
  static constexpr double kMaxScaleRelStd = 0.10;
  /// Rotation-only residual over the epipolar noise level below which t is not observed.
  static constexpr double kMinParallaxToNoise = 2.5;

  /// Throws InvalidParameter (params.validate()).
  explicit RelativePoseEstimator(const RelativePoseParams& params);

  /// Relative pose from matched pixel positions pts1[i] (frame 1) <-> pts2[i] (frame 2).
  /// `on_ground` holds 1 for each match whose feature lies on the ground (its class is a ground
  /// class, class_set.h) and 0 otherwise, or is empty (no scale then). Throws InvalidInput when the
  /// sizes differ or a point is not finite, and InvalidParameter when the intrinsics are not valid.
  /// Deterministic. `prior`, when given, is a predicted camera2_T_camera1 (e.g. from the pose
  /// filters): its rotation and translation direction seed the calibrated refinement in place of
  /// the global search over directions of t, which costs most of the time (measured: about 150 ms
  /// against a few ms per frame on the simulated drive).
  RelativePose estimate(const std::vector<cv::Point2f>& pts1, const std::vector<cv::Point2f>& pts2,
                        const std::vector<std::uint8_t>& on_ground,
                        const common::CameraIntrinsics& K,
                        const Eigen::Isometry3d* prior = nullptr) const;

  const RelativePoseParams& params() const { return params_; }

 private:
  RelativePoseParams params_;
};

}  // namespace ir_terrain::tracking
