#include "ir_terrain/offline/evaluation/tracking_evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/evaluation/segmentation_evaluation.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::offline::evaluation {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

double rotationAngleDeg(const Eigen::Matrix3d& R) {
  return common::toDegrees(Eigen::AngleAxisd(R).angle());
}

// Pixels with the same non-zero true label in both frames whose predicted label changed.
double blinking(const cv::Mat& truth_prev, const cv::Mat& truth, const cv::Mat& pred_prev,
                const cv::Mat& pred) {
  long stable = 0, changed = 0;
  for (int r = 0; r < truth.rows; ++r) {
    const auto* t0 = truth_prev.ptr<std::uint8_t>(r);
    const auto* t1 = truth.ptr<std::uint8_t>(r);
    const auto* p0 = pred_prev.ptr<std::uint8_t>(r);
    const auto* p1 = pred.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      if (t0[c] == 0 || t0[c] != t1[c]) continue;
      ++stable;
      changed += p0[c] != p1[c];
    }
  }
  return stable ? static_cast<double>(changed) / stable : 0.0;
}

// Chi-square quantiles at 95 %.
constexpr double kChi2Dof3 = 7.815, kChi2Dof6 = 12.592;

double share(const std::vector<double>& v, double bound) {
  if (v.empty()) return std::nan("");
  return static_cast<double>(
             std::count_if(v.begin(), v.end(), [bound](double x) { return x <= bound; })) /
         v.size();
}

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

struct Run {
  double blink_sum = 0, error_sum = 0, ms = 0;
  std::vector<double> blink;
};

}  // namespace

double normalisedErrorSquared(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance) {
  if (covariance.rows() != error.size() || covariance.cols() != error.size()) {
    throw common::InvalidInput("normalisedErrorSquared: a " + std::to_string(error.size()) +
                               "-vector against a " + std::to_string(covariance.rows()) + "x" +
                               std::to_string(covariance.cols()) + " covariance");
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success) return std::nan("");
  return error.dot(llt.solve(error));
}

Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& odom_T_true,
                                      const Eigen::Isometry3d& odom_T_estimated) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = odom_T_true.translation() - odom_T_estimated.translation();
  e.tail<3>() = rotationVector(odom_T_estimated.linear().transpose() * odom_T_true.linear());
  return e;
}

Eigen::Matrix<double, 6, 1> twistError(const Eigen::Isometry3d& odom_T_true_previous,
                                       const Eigen::Isometry3d& odom_T_true, double dt,
                                       const Eigen::Matrix<double, 6, 1>& estimated_twist) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = (odom_T_true.translation() - odom_T_true_previous.translation()) / dt -
                estimated_twist.head<3>();
  e.tail<3>() =
      rotationVector(odom_T_true_previous.linear().transpose() * odom_T_true.linear()) / dt -
      estimated_twist.tail<3>();
  return e;
}

TrackingEvaluation evaluateTracking(const offline::dataset::Dataset& dataset,
                                    std::shared_ptr<const learning::TerrainModel> model,
                                    const pipeline::TerrainPipelineParams& params, int max_frames,
                                    const std::function<void(int, int)>& progress) {
  if (!dataset.intrinsics()) {
    throw common::FileFormatError(dataset.dir() + ": tracking evaluation needs camera.yaml");
  }
  std::vector<std::string> frames = dataset.frames();
  if (max_frames > 0 && static_cast<int>(frames.size()) > max_frames) frames.resize(max_frames);
  for (const auto& f : frames) {
    if (!dataset.pose(f)) {
      throw common::FileFormatError(dataset.dir() + ": tracking evaluation needs a pose of frame " +
                                    f + " in poses.txt");
    }
  }
  if (frames.size() < 3) throw common::InvalidInput("tracking evaluation needs at least 3 frames");
  const common::CameraIntrinsics& k = *dataset.intrinsics();

  TrackingEvaluation e;
  e.frames = static_cast<int>(frames.size());
  std::vector<double> rot_err, dir_err, pred_rot_err, px_err, base_err, scale_err;
  std::vector<double> pose_nees, position_nees, rotation_nees, twist_nees;
  int measured = 0;
  double tracked = 0, classified = 0, features = 0;
  const int total_steps = 2 * e.frames;
  for (int pass = 0; pass < 2; ++pass) {
    const bool on = pass == 0;
    pipeline::TerrainPipelineParams p = params;
    p.tracking.enabled = on;
    pipeline::TerrainPipeline pipeline(model, p);
    pipeline::FrameResult result;
    cv::Mat truth_prev, pred_prev;
    Run run;
    Eigen::Isometry3d predicted_next = Eigen::Isometry3d::Identity(), estimate_prev;
    std::vector<cv::KeyPoint> previous_keypoints;
    bool have_prediction = false;
    const Eigen::Isometry3d first_world_T_camera = dataset.pose(frames[0])->world_T_camera;
    for (size_t i = 0; i < frames.size(); ++i) {
      const cv::Mat image = dataset.image(frames[i]);
      const cv::Mat truth = dataset.labels(frames[i]);
      const common::StampedPose gt = *dataset.pose(frames[i]);
      const auto start = std::chrono::steady_clock::now();
      pipeline.process(image, gt.stamp, k, result);
      run.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                    .count();
      run.error_sum += scoreSegmentation(truth, result.segmentation.labels).error;
      if (i > 0) {
        const double b = blinking(truth_prev, truth, pred_prev, result.segmentation.labels);
        run.blink_sum += b;
        run.blink.push_back(b);
      }
      if (on && i > 0) {
        const tracking::TrackingFrame& t = result.tracking;
        const common::StampedPose gt_prev = *dataset.pose(frames[i - 1]);
        const Eigen::Isometry3d gt_step = gt.world_T_camera.inverse() * gt_prev.world_T_camera;
        tracked += t.tracked;
        classified += result.classified;
        features += static_cast<double>(result.keypoints.size());
        if (t.pose_measured) {
          ++measured;
          const Eigen::Isometry3d& m = t.measured_current_T_previous;
          rot_err.push_back(rotationAngleDeg(m.linear().transpose() * gt_step.linear()));
          e.rot_err_series.push_back(rot_err.back());
          const double gt_len = gt_step.translation().norm(), m_len = m.translation().norm();
          if (gt_len > 1e-6 && m_len > 1e-9) {
            const double c = m.translation().dot(gt_step.translation()) / (m_len * gt_len);
            dir_err.push_back(common::toDegrees(std::acos(std::clamp(c, -1.0, 1.0))));
            if (std::isfinite(t.scale)) scale_err.push_back(std::abs(m_len - gt_len) / gt_len);
          }
        } else {
          e.rot_err_series.push_back(0);
        }
        if (t.state == tracking::TrackingState::kTracking) {
          // The truth in odom (the first camera pose, as the tracker starts it), against the
          // estimate and its covariance.
          const Eigen::Isometry3d odom_T_true =
              tracking::initialOdomTCamera() * first_world_T_camera.inverse() * gt.world_T_camera;
          const Eigen::Matrix<double, 6, 1> err = poseError(odom_T_true, t.odom_T_camera);
          pose_nees.push_back(normalisedErrorSquared(err, t.covariance));
          position_nees.push_back(normalisedErrorSquared(
              Eigen::Vector3d(err.head<3>()), Eigen::Matrix3d(t.covariance.topLeftCorner<3, 3>())));
          rotation_nees.push_back(
              normalisedErrorSquared(Eigen::Vector3d(err.tail<3>()),
                                     Eigen::Matrix3d(t.covariance.bottomRightCorner<3, 3>())));
          // The true twist over the frame interval: v in odom, w in the camera frame.
          const double dt = gt.stamp - gt_prev.stamp;
          const Eigen::Isometry3d odom_T_true_prev = tracking::initialOdomTCamera() *
                                                     first_world_T_camera.inverse() *
                                                     gt_prev.world_T_camera;
          twist_nees.push_back(normalisedErrorSquared(
              twistError(odom_T_true_prev, odom_T_true, dt, t.twist), t.twist_covariance));
        }
        if (have_prediction) {
          // Predicted rotation from the last frame to this one against the true one.
          const Eigen::Matrix3d predicted_step =
              (predicted_next.inverse() * estimate_prev).linear();
          pred_rot_err.push_back(rotationAngleDeg(predicted_step.transpose() * gt_step.linear()));
        }
        // Where matched features were found against where they were predicted, and against
        // where they were in the previous frame (the no-prediction baseline).
        std::vector<double> frame_px, frame_base;
        size_t m = 0;
        for (size_t f = 0; f < t.match_of.size(); ++f) {
          const int j = t.match_of[f];
          if (j < 0) continue;
          const cv::Point2f found = result.keypoints[f].pt;
          frame_px.push_back(cv::norm(found - t.predicted_position[m++]));
          frame_base.push_back(cv::norm(found - previous_keypoints[j].pt));
        }
        px_err.insert(px_err.end(), frame_px.begin(), frame_px.end());
        base_err.insert(base_err.end(), frame_base.begin(), frame_base.end());
        e.px_err_series.push_back(frame_px.empty() ? 0 : median(frame_px));
        e.baseline_px_series.push_back(frame_base.empty() ? 0 : median(frame_base));
      }
      if (on) {
        previous_keypoints = result.keypoints;
        predicted_next = result.tracking.odom_T_camera_predicted;
        estimate_prev = result.tracking.odom_T_camera;
        have_prediction = result.tracking.state == tracking::TrackingState::kTracking;
      }
      truth_prev = truth.clone();
      pred_prev = result.segmentation.labels.clone();
      if (progress) progress(pass * e.frames + static_cast<int>(i) + 1, total_steps);
    }
    const int steps = e.frames - 1;
    if (on) {
      e.blink_on = run.blink_sum / steps;
      e.error_on = run.error_sum / e.frames;
      e.ms_per_frame_on = run.ms / e.frames;
      e.blink_on_series = run.blink;
    } else {
      e.blink_off = run.blink_sum / steps;
      e.error_off = run.error_sum / e.frames;
      e.ms_per_frame_off = run.ms / e.frames;
      e.blink_off_series = run.blink;
    }
  }
  const int steps = e.frames - 1;
  e.rot_err_deg = median(rot_err);
  e.trans_dir_err_deg = median(dir_err);
  e.pred_rot_err_deg = median(pred_rot_err);
  e.pred_px_err = median(px_err);
  e.baseline_px_err = median(base_err);
  e.scale_err = median(scale_err);
  e.measured_share = static_cast<double>(measured) / steps;
  e.tracked_per_frame = tracked / steps;
  e.classified_share_on = features > 0 ? classified / features : 1.0;
  e.pose_nees_median = median(pose_nees);
  e.pose_nees_share95 = share(pose_nees, kChi2Dof6);
  e.position_nees_share95 = share(position_nees, kChi2Dof3);
  e.rotation_nees_share95 = share(rotation_nees, kChi2Dof3);
  e.twist_nees_median = median(twist_nees);
  e.twist_nees_share95 = share(twist_nees, kChi2Dof6);
  return e;
}

std::string trackingJson(const TrackingEvaluation& e) {
  std::ostringstream out;
  out.precision(6);
  auto field = [&](const char* name, double v, bool last = false) {
    out << "  \"" << name << "\": ";
    if (std::isfinite(v))
      out << v;
    else
      out << "null";
    out << (last ? "\n" : ",\n");
  };
  out << "{\n";
  field("frames", e.frames);
  field("blink_on", e.blink_on);
  field("blink_off", e.blink_off);
  field("error_on", e.error_on);
  field("error_off", e.error_off);
  field("rot_err_deg", e.rot_err_deg);
  field("trans_dir_err_deg", e.trans_dir_err_deg);
  field("pred_rot_err_deg", e.pred_rot_err_deg);
  field("pred_px_err", e.pred_px_err);
  field("baseline_px_err", e.baseline_px_err);
  field("scale_err", e.scale_err);
  field("ms_per_frame_on", e.ms_per_frame_on);
  field("ms_per_frame_off", e.ms_per_frame_off);
  field("measured_share", e.measured_share);
  field("tracked_per_frame", e.tracked_per_frame);
  field("classified_share_on", e.classified_share_on);
  field("pose_nees_median", e.pose_nees_median);
  field("pose_nees_share95", e.pose_nees_share95);
  field("position_nees_share95", e.position_nees_share95);
  field("rotation_nees_share95", e.rotation_nees_share95);
  field("twist_nees_median", e.twist_nees_median);
  field("twist_nees_share95", e.twist_nees_share95, true);
  out << "}\n";
  return out.str();
}

std::string trackingText(const TrackingEvaluation& e) {
  char buffer[1800];
  std::snprintf(
      buffer, sizeof(buffer),
      "tracking over %d frames\n"
      "  blinking:            %.4f with tracking, %.4f without (share of stable pixels)\n"
      "  per-image error:     %.2f %% with tracking, %.2f %% without\n"
      "  time per frame:      %.2f ms with tracking, %.2f ms without\n"
      "  classified features: %.1f %% with tracking (the rest kept a tracked membership)\n"
      "  matched per frame:   %.0f; relative pose measured on %.1f %% of the frames\n"
      "  measured motion:     rotation error %.3f deg, translation direction error %.2f deg "
      "(medians)\n"
      "  predicted motion:    rotation error %.3f deg (median)\n"
      "  feature positions:   predicted %.2f px off, previous position %.2f px off (medians)\n"
      "  height scale:        step length error %.1f %% (median)\n"
      "  covariance honesty:  pose NEES median %.3g, %.1f %% of frames inside the 95 %% bound "
      "(position %.1f %%, rotation %.1f %%); twist NEES median %.3g, %.1f %% inside\n",
      e.frames, e.blink_on, e.blink_off, 100 * e.error_on, 100 * e.error_off, e.ms_per_frame_on,
      e.ms_per_frame_off, 100 * e.classified_share_on, e.tracked_per_frame, 100 * e.measured_share,
      e.rot_err_deg, e.trans_dir_err_deg, e.pred_rot_err_deg, e.pred_px_err, e.baseline_px_err,
      100 * e.scale_err, e.pose_nees_median, 100 * e.pose_nees_share95,
      100 * e.position_nees_share95, 100 * e.rotation_nees_share95, e.twist_nees_median,
      100 * e.twist_nees_share95);
  return buffer;
}

cv::Mat plotSeries(const std::vector<std::vector<double>>& series,
                   const std::vector<std::string>& names, const std::string& title,
                   const std::string& y_label, int width, int height) {
  static const cv::Scalar kColours[] = {
      {200, 90, 30}, {30, 120, 230}, {60, 170, 60}, {160, 60, 160}};
  const int left = 70, right = 20, top = 40, bottom = 40;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  size_t n = 0;
  double y_max = 1e-12;
  for (const auto& s : series) {
    n = std::max(n, s.size());
    for (double v : s) {
      if (std::isfinite(v)) y_max = std::max(y_max, v);
    }
  }
  const cv::Rect plot(left, top, width - left - right, height - top - bottom);
  cv::rectangle(img, plot, cv::Scalar(0, 0, 0));
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", y_max);
  cv::putText(img, text, {5, top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "0", {left - 15, top + plot.height}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, y_label, {5, height / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "frame", {left + plot.width / 2, height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar colour = kColours[s % 4];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < series[s].size(); ++i) {
      const double v = std::isfinite(series[s][i]) ? series[s][i] : 0.0;
      points.emplace_back(
          left + static_cast<int>(i * (plot.width - 1) / std::max<size_t>(1, n - 1)),
          top + plot.height - 1 - static_cast<int>(v / y_max * (plot.height - 1)));
    }
    if (points.size() > 1) cv::polylines(img, points, false, colour, 1, cv::LINE_AA);
    if (s < names.size()) {
      const cv::Point at(left + plot.width - 230, top + 18 + 18 * static_cast<int>(s));
      cv::line(img, at, at + cv::Point(20, 0), colour, 2);
      cv::putText(img, names[s], at + cv::Point(26, 4), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  return img;
}

}  // namespace ir_terrain::offline::evaluation
