#include "ir_terrain/pipeline/terrain_pipeline.h"

#include <chrono>

#include "ir_terrain/common/errors.h"

namespace ir_terrain {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

void TerrainPipelineParams::validate() const {
  segmentation.validate();
  gain.validate();
}

TerrainPipeline::TerrainPipeline(std::shared_ptr<const learning::TerrainModel> model,
                                 const TerrainPipelineParams& params)
    : model_(std::move(model)),
      params_(params),
      gain_(params.gain),
      usurf_(model_ ? model_->features : USurfParams()),
      segmenter_(params.segmentation) {
  if (!model_ || !model_->classifier) throw InvalidInput("terrain pipeline: no model");
  params_.validate();
}

void TerrainPipeline::setParams(const TerrainPipelineParams& params) {
  params.validate();
  params_ = params;
  gain_.setParams(params.gain);
  segmenter_.setParams(params.segmentation);
}

void TerrainPipeline::setFeatureParams(const USurfParams& params) {
  if (params.descriptor.subregions != model_->features.descriptor.subregions) {
    throw InvalidParameter(
        "the descriptor layout (subregions = " + std::to_string(params.descriptor.subregions) +
        ") must stay the model's (" + std::to_string(model_->features.descriptor.subregions) + ")");
  }
  usurf_ = USurf(params);
}

void TerrainPipeline::process(const cv::Mat& image, FrameResult& out) {
  if (image.empty()) throw InvalidInput("terrain pipeline: empty frame");
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1) {
    throw InvalidInput("terrain pipeline: frames must be 8- or 16-bit single-channel");
  }
  auto t = Clock::now();
  gain_.apply(image, out.image8);
  out.times.gain_ms = msSince(t);

  t = Clock::now();
  usurf_.detectAndDescribe(out.image8, out.keypoints, out.descriptors);
  out.times.features_ms = msSince(t);

  t = Clock::now();
  model_->classifier->classify(out.descriptors, out.memberships);
  out.times.classify_ms = msSince(t);

  t = Clock::now();
  positions_.resize(out.keypoints.size());
  for (size_t i = 0; i < out.keypoints.size(); ++i) positions_[i] = out.keypoints[i].pt;
  segmenter_.segment(positions_, out.memberships, image.size(), out.segmentation);
  out.times.segment_ms = msSince(t);
}

}  // namespace ir_terrain
