// How well tracking works on a dataset with ground-truth poses (the simulator's drive): the
// method's claims that tracking reduces blinking and speeds segmentation, measured, and the
// accuracy of the measured and predicted motion.
//
// The drive is run twice through the pipeline, frame after frame in name order: with tracking
// and without. Blinking = the share of pixels labelled in the ground truth of two consecutive
// frames with the same true label whose predicted label changes from one frame to the next.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"

namespace ir_terrain::offline::evaluation {

struct TrackingEvaluation {
  int frames = 0;
  double blink_on = 0, blink_off = 0;  ///< shares, 0-1
  double error_on = 0, error_off = 0;  ///< mean per-image error, shares
  double rot_err_deg = 0;              ///< median error of the measured relative rotation
  double trans_dir_err_deg = 0;        ///< median angle between measured and true step
  double pred_rot_err_deg = 0;         ///< median error of the predicted next rotation
  double pred_px_err = 0;              ///< median |predicted - found| of matched features
  double baseline_px_err = 0;          ///< median |previous - found| (no prediction)
  double scale_err = 0;                ///< median relative error of the metric step length
  double ms_per_frame_on = 0, ms_per_frame_off = 0;
  double measured_share = 0;       ///< frames with a measured relative pose
  double tracked_per_frame = 0;    ///< matched features per frame
  double classified_share_on = 0;  ///< features classified with tracking on (skipping)
  /// How honest the covariances are: the normalised estimation error squared e^T P^-1 e of
  /// each tracked frame, against the truth (odom is the first camera pose), with P the
  /// tracker's covariance. Medians, and the share of frames inside the chi-square 95 % bound
  /// (6 dof: 12.59; 3 dof: 7.81), which an honest covariance meets for 95 % of the frames.
  /// Pose: [position (odom); rotation (camera)] of odom_T_camera; twist: [v (odom); w
  /// (camera)] against the true motion over the frame interval.
  double pose_nees_median = 0, pose_nees_share95 = 0;
  double position_nees_share95 = 0, rotation_nees_share95 = 0;
  double twist_nees_median = 0, twist_nees_share95 = 0;
  /// Per frame (index = frame - 1), for plots.
  std::vector<double> blink_on_series, blink_off_series, rot_err_series, px_err_series,
      baseline_px_series;
};

/// e^T P^-1 e (by a Cholesky factorisation): NaN when P is not symmetric positive definite.
/// Throws InvalidInput when the sizes differ.
double normalisedErrorSquared(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance);

/// The error of an estimated odom_T_camera against the true one, in the order of
/// TrackingFrame::covariance: [true - estimated position (odom); rotation vector of
/// estimated^-1 * true (camera)].
Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& odom_T_true,
                                      const Eigen::Isometry3d& odom_T_estimated);

/// The error of an estimated twist [v (odom); w (camera)] against the true motion from
/// odom_T_true_previous to odom_T_true over dt seconds, in the order of
/// TrackingFrame::twist_covariance.
Eigen::Matrix<double, 6, 1> twistError(const Eigen::Isometry3d& odom_T_true_previous,
                                       const Eigen::Isometry3d& odom_T_true, double dt,
                                       const Eigen::Matrix<double, 6, 1>& estimated_twist);

/// Runs the evaluation on up to `max_frames` consecutive frames (0 = all). Throws
/// FileFormatError when the dataset has no camera.yaml or no poses.txt.
TrackingEvaluation evaluateTracking(const offline::dataset::Dataset& dataset,
                                    std::shared_ptr<const learning::TerrainModel> model,
                                    const pipeline::TerrainPipelineParams& params,
                                    int max_frames = 0,
                                    const std::function<void(int, int)>& progress = {});

/// The figures as JSON (the keys of tracking.json) and as text.
std::string trackingJson(const TrackingEvaluation& e);
std::string trackingText(const TrackingEvaluation& e);

/// A line plot of per-frame series (one colour each), with a legend; values >= 0.
cv::Mat plotSeries(const std::vector<std::vector<double>>& series,
                   const std::vector<std::string>& names, const std::string& title,
                   const std::string& y_label, int width = 900, int height = 360);

}  // namespace ir_terrain::offline::evaluation
