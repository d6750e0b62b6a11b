// libFuzzer target: bytes -> decoded image of any size and type -> the core per-frame pipeline
// (gain control, U-SURF features, classification, segmentation and, when asked, tracking). The
// promise of TerrainPipeline::process(): an 8- or 16-bit single-channel frame gives a label
// image of its size with values 0-3, a confidence in [0, 1] and one finite descriptor and
// membership per feature inside the image; any other frame is refused with InvalidInput. Any
// other exception, a crash, a sanitizer report or a broken promise is a finding.
//
// Input: byte 0 chooses the model (bits 0-1: the shipped mlp-lm, the shipped mlp-rprop, a small
// nearest-neighbour model) and tracking (bit 2: a second frame, the first shifted by a few
// pixels, is tracked against it); the rest is the image (fuzz_image.h).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "fuzz_image.h"
#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"

namespace {

using ir_terrain::learning::TerrainModel;

// Decoded images larger than this are skipped: the fuzzer should spend its time on content,
// not on pixels (large frames are covered by test_terrain_pipeline_bad_input.cpp).
constexpr int kMaxPixels = 160 * 160;
constexpr int kMaxRawSide = 96;

std::shared_ptr<const TerrainModel> shippedModel(const std::string& name) {
  return std::make_shared<const TerrainModel>(ir_terrain::learning::loadModel(
      std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/" + name));
}

std::shared_ptr<const TerrainModel> smallNearestNeighborModel() {
  cv::Mat descriptors(90, 36, CV_32F);
  cv::RNG rng(3);
  rng.fill(descriptors, cv::RNG::UNIFORM, -0.5, 0.5);
  std::vector<int> labels(descriptors.rows);
  // Eight classes: memberships wider than one vector in the segmentation.
  std::vector<ir_terrain::common::TerrainClassInfo> classes;
  for (int c = 1; c <= 8; ++c) {
    classes.push_back(
        {"class" + std::to_string(c), ir_terrain::common::paletteColor(c), c % 2 == 1});
  }
  for (int i = 0; i < descriptors.rows; ++i) labels[i] = 1 + i % 8;
  auto nn = std::make_shared<ir_terrain::learning::NearestNeighborClassifier>();
  nn->train(descriptors, labels, 8);
  auto model = std::make_shared<TerrainModel>();
  model->classes = ir_terrain::common::ClassSet(std::move(classes));
  model->classifier = nn;
  return model;
}

const std::shared_ptr<const TerrainModel>& model(int choice) {
  static const std::shared_ptr<const TerrainModel> models[] = {
      shippedModel("mlp-lm.yml"), shippedModel("mlp-rprop.yml"), smallNearestNeighborModel()};
  return models[choice % 3];
}

[[noreturn]] void brokenPromise(const std::string& what, const cv::Mat& image) {
  std::fprintf(stderr, "pipeline on a %dx%d %s frame: %s\n", image.cols, image.rows,
               cv::typeToString(image.type()).c_str(), what.c_str());
  std::abort();
}

void checkResult(const cv::Mat& image, const ir_terrain::pipeline::FrameResult& r,
                 int class_count) {
  const ir_terrain::segmentation::Segmentation& s = r.segmentation;
  if (s.labels.type() != CV_8UC1 || s.labels.size() != image.size()) {
    brokenPromise("label image of another size or type", image);
  }
  double max_label = 0;
  cv::minMaxLoc(s.labels, nullptr, &max_label);
  if (max_label > class_count) brokenPromise("unknown label value", image);
  if (s.confidence.type() != CV_32FC1 || s.confidence.size() != image.size() ||
      !cv::checkRange(s.confidence, true, nullptr, 0.0, 1.0001)) {
    brokenPromise("confidence of another size or outside [0, 1]", image);
  }
  const int n = static_cast<int>(r.keypoints.size());
  if (r.descriptors.rows != n || r.memberships.rows != n) {
    brokenPromise("descriptor or membership rows do not match the features", image);
  }
  if (n > 0 && (!cv::checkRange(r.descriptors) ||
                !cv::checkRange(r.memberships, true, nullptr, 0.0, 1.0001))) {
    brokenPromise("non-finite descriptor or membership outside [0, 1]", image);
  }
  for (const auto& k : r.keypoints) {
    if (!(k.pt.x >= 0 && k.pt.y >= 0 && k.pt.x < image.cols && k.pt.y < image.rows)) {
      brokenPromise("feature outside the image", image);
    }
  }
  if (!r.tracking.odom_T_camera.matrix().allFinite()) brokenPromise("non-finite pose", image);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // OpenCV reads its decoder limit once: keep decoded images within what a fuzzer can afford.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "4194304", 1);
  model(0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int flags = data[0];
  cv::Mat image;
  try {
    image = ir_terrain::fuzz::imageFromBytes(data + 1, size - 1, kMaxRawSide);
  } catch (const cv::Exception&) {
    return 0;  // OpenCV's decoder refused the file
  }
  if (image.total() > static_cast<size_t>(kMaxPixels)) return 0;
  const bool supported = !image.empty() && (image.type() == CV_8UC1 || image.type() == CV_16UC1);

  ir_terrain::pipeline::TerrainPipelineParams params;
  params.tracking.enabled = true;
  ir_terrain::pipeline::TerrainPipeline pipeline(model(flags & 3), params);
  const int class_count = model(flags & 3)->classes.size();
  ir_terrain::pipeline::FrameResult result;
  const bool tracking = flags & 4;
  const auto intrinsics = ir_terrain::common::CameraIntrinsics::fromFieldOfView(
      std::max(image.cols, 1), std::max(image.rows, 1), 50.0);
  try {
    if (tracking) {
      pipeline.process(image, 10.0, intrinsics, result);
    } else {
      pipeline.process(image, result);
    }
  } catch (const ir_terrain::common::InvalidInput& e) {
    if (supported) brokenPromise(std::string("refused: ") + e.what(), image);
    return 0;
  }
  if (!supported) brokenPromise("accepted", image);
  checkResult(image, result, class_count);
  if (tracking) {
    // The next frame: the scene moved a few pixels right and down.
    const int dx = std::min(3, image.cols - 1), dy = std::min(2, image.rows - 1);
    cv::Mat next(image.size(), image.type(), cv::Scalar::all(0));
    image(cv::Rect(0, 0, image.cols - dx, image.rows - dy))
        .copyTo(next(cv::Rect(dx, dy, image.cols - dx, image.rows - dy)));
    pipeline.process(next, 10.0 + 1.0 / 30, intrinsics, result);
    checkResult(next, result, class_count);
  }
  return 0;
}
