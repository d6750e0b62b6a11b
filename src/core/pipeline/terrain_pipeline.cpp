#include "ir_terrain/pipeline/terrain_pipeline.h"

#include <atomic>
#include <chrono>
#include <cstring>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::pipeline {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Result tokens unique across pipelines, so a result filled by another pipeline is never held.
std::atomic<std::uint64_t> next_sequence{1};

bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const size_t row_bytes = a.cols * a.elemSize();
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), row_bytes) != 0) return false;
  }
  return true;
}

}  // namespace

void TerrainPipelineParams::validate() const {
  common::requireParameter(max_frozen_s >= 0, "TerrainPipelineParams", "max_frozen_s", max_frozen_s,
                           "must be >= 0");
  segmentation.validate();
  gain.validate();
  tracking.validate();
}

namespace {

void checkModel(const learning::TerrainModel* model) {
  if (!model || !model->classifier) throw common::InvalidInput("terrain pipeline: no model");
  learning::requireClassifierOfItsClasses(*model, "terrain pipeline");
}

}  // namespace

TerrainPipeline::TerrainPipeline(std::shared_ptr<const learning::TerrainModel> model,
                                 const TerrainPipelineParams& params)
    : model_(std::move(model)),
      params_(params),
      gain_(params.gain),
      usurf_(model_ ? model_->features : features::USurfParams()),
      segmenter_(params.segmentation),
      tracker_(params.tracking) {
  checkModel(model_.get());
  params_.validate();
}

void TerrainPipeline::setParams(const TerrainPipelineParams& params) {
  params.validate();
  params_ = params;
  gain_.setParams(params.gain);
  segmenter_.setParams(params.segmentation);
  tracker_.setParams(params.tracking);
  last_sequence_ = 0;  // the next frame follows the new settings, even if it repeats the last
}

void TerrainPipeline::setFeatureParams(const features::USurfParams& params) {
  if (params.descriptor.subregions != model_->features.descriptor.subregions) {
    throw common::InvalidParameter(
        "the descriptor layout (subregions = " + std::to_string(params.descriptor.subregions) +
        ") must stay the model's (" + std::to_string(model_->features.descriptor.subregions) + ")");
  }
  usurf_ = features::USurf(params);
  last_sequence_ = 0;
}

void TerrainPipeline::setModel(std::shared_ptr<const learning::TerrainModel> model) {
  checkModel(model.get());
  // The tracked features' descriptors and memberships must fit the new model.
  const bool same_layout =
      model->features.descriptor.subregions == model_->features.descriptor.subregions &&
      model->classes.names() == model_->classes.names();
  usurf_ = features::USurf(model->features);
  model_ = std::move(model);
  if (!same_layout) tracker_.reset();  // the tracked descriptors could not be matched
  last_sequence_ = 0;
}

void TerrainPipeline::process(const cv::Mat& image, FrameResult& out) {
  run(image, nullptr, nullptr, out);
}

void TerrainPipeline::process(const cv::Mat& image, double stamp,
                              const common::CameraIntrinsics& intrinsics, FrameResult& out) {
  run(image, &stamp, &intrinsics, out);
}

void TerrainPipeline::run(const cv::Mat& image, const double* stamp,
                          const common::CameraIntrinsics* intrinsics, FrameResult& out) {
  if (image.empty()) throw common::InvalidInput("terrain pipeline: empty frame");
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1) {
    throw common::InvalidInput(
        "terrain pipeline: frame of type " + cv::typeToString(image.type()) +
        ": frames must be 8- or 16-bit single-channel (CV_8UC1 or CV_16UC1)");
  }
  const bool tracking = stamp && intrinsics && params_.tracking.enabled;
  if (intrinsics) intrinsics->validate();
  auto t = Clock::now();
  const bool repeats = params_.hold_frozen_frames && last_sequence_ != 0 &&
                       tracking == last_tracking_ && sameImage(image, last_input_);
  // Time going backwards starts anew; a freeze longer than max_frozen_s is a stuck camera.
  const bool in_order = !stamp || *stamp > last_stamp_;
  const bool within_limit = !stamp || *stamp - freeze_start_ <= params_.max_frozen_s;
  if (repeats && in_order && within_limit && out.sequence == last_sequence_) {
    if (tracking) tracker_.hold(*stamp, out.tracking);
    if (stamp) last_stamp_ = *stamp;
    out.frozen = true;
    out.times = StageTimes();
    out.times.pose_ms = msSince(t);
    return;
  }
  out.sequence = 0;  // until this run has filled `out`
  out.frozen = false;
  gain_.apply(image, out.image8);
  out.times.gain_ms = msSince(t);

  t = Clock::now();
  usurf_.detectAndDescribe(out.image8, out.keypoints, out.descriptors);
  out.times.features_ms = msSince(t);

  t = Clock::now();
  tracking::TrackingFrame& track = out.tracking;
  if (tracking) {
    tracker_.match(*stamp, out.keypoints, out.descriptors, track);
  } else {
    track = tracking::TrackingFrame();
    track.match_of.assign(out.keypoints.size(), -1);
  }
  out.times.match_ms = msSince(t);

  // Classify what needs it: every feature, or only the new ones when tracked features keep the
  // membership of their predecessor.
  t = Clock::now();
  const auto& tp = params_.tracking;
  const bool transfer = tracking && tp.transfer_memberships;
  const int n = static_cast<int>(out.keypoints.size());
  if (transfer && tp.skip_classifier && track.tracked > 0) {
    unmatched_.clear();
    for (int i = 0; i < n; ++i) {
      if (track.match_of[i] < 0) unmatched_.push_back(i);
    }
    unmatched_descriptors_.create(static_cast<int>(unmatched_.size()), out.descriptors.cols,
                                  CV_32F);
    for (size_t k = 0; k < unmatched_.size(); ++k) {
      out.descriptors.row(unmatched_[k]).copyTo(unmatched_descriptors_.row(static_cast<int>(k)));
    }
    model_->classifier->classify(unmatched_descriptors_, unmatched_memberships_);
    out.memberships.create(n, model_->classes.size(), CV_32F);
    for (size_t k = 0; k < unmatched_.size(); ++k) {
      unmatched_memberships_.row(static_cast<int>(k)).copyTo(out.memberships.row(unmatched_[k]));
    }
    out.classified = static_cast<int>(unmatched_.size());
  } else {
    model_->classifier->classify(out.descriptors, out.memberships);
    out.classified = n;
  }
  if (transfer) {
    // Skipped features have no membership of their own (the rows hold whatever was there):
    // they take the predecessor's; classified ones blend the two.
    const bool classified_all = out.classified == n;
    const float keep = static_cast<float>(tp.transfer_blend);
    for (int i = 0; i < n; ++i) {
      const int j = track.match_of[i];
      if (j < 0) continue;
      const float* previous = tracker_.previousMembership(j);
      float* m = out.memberships.ptr<float>(i);
      for (int c = 0; c < out.memberships.cols; ++c) {
        m[c] = classified_all ? keep * previous[c] + (1 - keep) * m[c] : previous[c];
      }
    }
  }
  out.times.classify_ms = msSince(t);

  t = Clock::now();
  positions_.resize(out.keypoints.size());
  for (size_t i = 0; i < out.keypoints.size(); ++i) positions_[i] = out.keypoints[i].pt;
  segmenter_.segment(positions_, out.memberships, image.size(), out.segmentation);
  out.times.segment_ms = msSince(t);

  t = Clock::now();
  if (tracking) {
    tracker_.finish(*stamp, out.keypoints, out.descriptors, out.memberships, model_->classes,
                    *intrinsics, track);
  }
  out.times.pose_ms = msSince(t);

  if (params_.hold_frozen_frames) image.copyTo(last_input_);
  out.sequence = last_sequence_ = next_sequence++;
  last_tracking_ = tracking;
  if (stamp) {
    if (!repeats || !in_order) freeze_start_ = *stamp;
    last_stamp_ = *stamp;
  }
}

}  // namespace ir_terrain::pipeline
