// The per-frame terrain pipeline: gain control (16-bit cameras) -> U-SURF features (with the
// settings the model was trained with) -> [matching to the previous frame, membership transfer]
// -> per-feature memberships -> dense segmentation -> [relative pose, pose filters, prediction].
// The bracketed tracking stages run when process() is given a time stamp and intrinsics.
// Shared by `ir_terrain evaluate`, the benchmarks and the nodelet. One instance per thread;
// buffers are reused from frame to frame.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/features/usurf.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/gain_control.h"
#include "ir_terrain/segmentation/membership_segmenter.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::pipeline {

struct TerrainPipelineParams {
  segmentation::SegmentationParams segmentation;
  GainControlParams gain;
  tracking::TrackingParams tracking;
  /// A frame bit-identical to the last one (a thermal camera's flat-field correction freezes
  /// the image for 1-3 s) repeats the last result instead of being processed: no flicker, no
  /// "no motion" tracking failures, the pose follows the motion model.
  bool hold_frozen_frames = true;
  /// Longest freeze held, s (with time stamps): a camera that repeats one image for longer is
  /// treated as stuck, and its frames are processed again (tracking then reports the failure).
  double max_frozen_s = 5.0;
  void validate() const;
};

/// Wall-clock time of each stage of the last frame, milliseconds.
struct StageTimes {
  double gain_ms = 0, features_ms = 0, match_ms = 0, classify_ms = 0, segment_ms = 0, pose_ms = 0;
  double total() const {
    return gain_ms + features_ms + match_ms + classify_ms + segment_ms + pose_ms;
  }
};

struct FrameResult {
  cv::Mat image8;  ///< the 8-bit image the features were computed on
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  ///< CV_32F, one row per keypoint
  cv::Mat memberships;  ///< CV_32F, keypoints x the model's classes
  int classified = 0;   ///< features the classifier ran on (the others kept a tracked membership)
  segmentation::Segmentation segmentation;
  tracking::TrackingFrame tracking;  ///< state "off" without tracking
  StageTimes times;
  /// The frame repeated the last one (hold_frozen_frames): everything but the pose was kept.
  bool frozen = false;
  /// Which pipeline run filled this result (0: none): a frozen frame can only be held when
  /// `out` still holds the last frame's result, i.e. the same FrameResult is passed each frame.
  std::uint64_t sequence = 0;
};

class TerrainPipeline {
 public:
  TerrainPipeline(std::shared_ptr<const learning::TerrainModel> model,
                  const TerrainPipelineParams& params = {});

  /// Processes one CV_8UC1 or CV_16UC1 frame without tracking. Throws InvalidInput for an empty
  /// frame or another type; the pipeline stays usable for the next frame. Pass the same `out`
  /// every frame: its buffers are reused, and a frozen frame keeps it (see hold_frozen_frames).
  void process(const cv::Mat& image, FrameResult& out);
  /// Processes one frame with tracking (when params.tracking.enabled): `stamp` in seconds.
  void process(const cv::Mat& image, double stamp, const common::CameraIntrinsics& intrinsics,
               FrameResult& out);
  /// Forgets the tracked features and the pose (a new odom frame starts with the next frame).
  void resetTracking() {
    tracker_.reset();
    last_sequence_ = 0;
  }

  /// Changes the runtime parameters (segmentation, gain) between frames.
  void setParams(const TerrainPipelineParams& params);
  /// Changes the feature detector's settings between frames (threshold, cell size); the
  /// descriptor layout must stay the model's.
  void setFeatureParams(const features::USurfParams& params);

  /// Replaces the model between frames (its feature settings too). Tracking goes on unless
  /// the descriptor layout or the classes changed. Throws InvalidInput for a null model and for
  /// one whose classifier tells another number of classes apart than it names; `*this`
  /// unchanged.
  void setModel(std::shared_ptr<const learning::TerrainModel> model);

  const TerrainPipelineParams& params() const { return params_; }
  const learning::TerrainModel& model() const { return *model_; }

 private:
  std::shared_ptr<const learning::TerrainModel> model_;
  TerrainPipelineParams params_;
  GainControl gain_;
  features::USurf usurf_;
  segmentation::MembershipSegmenter segmenter_;
  tracking::TerrainTracker tracker_;
  std::vector<cv::Point2f> positions_;
  std::vector<int> unmatched_;
  cv::Mat unmatched_descriptors_, unmatched_memberships_;

  // Frozen-frame detection: a copy of the last processed input and what processed it.
  cv::Mat last_input_;
  std::uint64_t last_sequence_ = 0;
  bool last_tracking_ = false;
  double last_stamp_ = 0;
  double freeze_start_ = 0;  // stamp of the last frame that differed from its predecessor

  void run(const cv::Mat& image, const double* stamp, const common::CameraIntrinsics* intrinsics,
           FrameResult& out);
};

}  // namespace ir_terrain::pipeline
