// Frames a camera or a file may deliver that are not the 640x512 the models were trained on:
// empty, 1x1, odd sizes, views into larger images, larger than 4K and unsupported types. Each is
// either processed into a label image of its own size or refused with InvalidInput naming the
// problem, and the pipeline keeps working on the next frame. The model is the shipped one
// (shipped_model.h).
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "shipped_model.h"

namespace ir_terrain::pipeline {
namespace {

using test::kStaleModel;
using test::shippedModel;

// Blobs of many sizes on a gradient: features at every scale, anywhere in the frame.
cv::Mat texturedFrame(int width, int height, int type, std::uint64_t seed) {
  cv::Mat image(height, width, CV_8UC1);
  for (int r = 0; r < height; ++r) {
    image.row(r).setTo(60 + 80 * r / std::max(1, height - 1));
  }
  cv::RNG rng(seed);
  const int blobs = std::max(1, width * height / 2000);
  for (int i = 0; i < blobs; ++i) {
    cv::circle(image, {rng.uniform(0, width), rng.uniform(0, height)}, rng.uniform(2, 14),
               rng.uniform(0, 256), cv::FILLED);
  }
  cv::GaussianBlur(image, image, {0, 0}, 1.2);
  if (type == CV_16UC1) image.convertTo(image, CV_16UC1, 40.0, 20000.0);
  return image;
}

// What every processed frame must satisfy.
void expectValidResult(const cv::Mat& image, const FrameResult& r) {
  ASSERT_EQ(r.segmentation.labels.size(), image.size());
  ASSERT_EQ(r.segmentation.labels.type(), CV_8UC1);
  ASSERT_EQ(r.segmentation.confidence.size(), image.size());
  double max_label = 0;
  cv::minMaxLoc(r.segmentation.labels, nullptr, &max_label);
  EXPECT_LE(max_label, r.memberships.cols);
  ASSERT_EQ(r.descriptors.rows, static_cast<int>(r.keypoints.size()));
  ASSERT_EQ(r.memberships.rows, static_cast<int>(r.keypoints.size()));
  if (!r.keypoints.empty()) {
    EXPECT_TRUE(cv::checkRange(r.descriptors));
    EXPECT_TRUE(cv::checkRange(r.memberships, true, nullptr, 0.0, 1.0 + 1e-6));
  }
  for (const auto& k : r.keypoints) {
    EXPECT_TRUE(k.pt.x >= 0 && k.pt.y >= 0 && k.pt.x < image.cols && k.pt.y < image.rows) << k.pt;
  }
}

std::string refusal(TerrainPipeline& pipeline, const cv::Mat& image) {
  FrameResult result;
  try {
    pipeline.process(image, result);
  } catch (const common::InvalidInput& e) {
    return e.what();
  }
  return "accepted";
}

TEST(TerrainPipelineInputs, EmptyFrameIsRefused) {
  TerrainPipeline pipeline(shippedModel());
  EXPECT_NE(refusal(pipeline, cv::Mat()).find("empty frame"), std::string::npos);
  EXPECT_NE(refusal(pipeline, cv::Mat(0, 640, CV_8UC1)).find("empty frame"), std::string::npos);
}

TEST(TerrainPipelineInputs, UnsupportedTypesAreRefusedByName) {
  TerrainPipeline pipeline(shippedModel());
  for (int type :
       {CV_8UC3, CV_8UC4, CV_16UC3, CV_8SC1, CV_16SC1, CV_32SC1, CV_32FC1, CV_64FC1, CV_16FC1}) {
    const cv::Mat image(32, 32, type, cv::Scalar::all(1));
    const std::string message = refusal(pipeline, image);
    EXPECT_NE(message.find(cv::typeToString(type)), std::string::npos)
        << cv::typeToString(type) << ": " << message;
  }
}

TEST(TerrainPipelineInputs, TinyAndOddSizedFramesGiveLabelsOfTheirSize) {
  TerrainPipeline pipeline(shippedModel());
  FrameResult result;
  for (int type : {CV_8UC1, CV_16UC1}) {
    for (const cv::Size size :
         {cv::Size(1, 1), cv::Size(2, 1), cv::Size(1, 700), cv::Size(700, 1), cv::Size(7, 5),
          cv::Size(31, 17), cv::Size(641, 479), cv::Size(333, 1001)}) {
      SCOPED_TRACE(cv::typeToString(type) + " " + std::to_string(size.width) + "x" +
                   std::to_string(size.height));
      const cv::Mat image = texturedFrame(size.width, size.height, type, size.area());
      pipeline.process(image, result);
      expectValidResult(image, result);
      if (size.width < 20 || size.height < 20) {
        // Too small for the smallest filter: no features, every pixel unknown.
        EXPECT_TRUE(result.keypoints.empty());
        EXPECT_EQ(cv::countNonZero(result.segmentation.labels), 0);
      }
    }
  }
  // The odd-sized frames large enough for the filters did find features.
  const cv::Mat odd = texturedFrame(641, 479, CV_8UC1, 5);
  pipeline.process(odd, result);
  EXPECT_GT(result.keypoints.size(), 50u);
  EXPECT_GT(cv::countNonZero(result.segmentation.labels), odd.total() / 2) << kStaleModel;
}

TEST(TerrainPipelineInputs, TinyFramesWithTrackingKeepAFinitePose) {
  TerrainPipelineParams params;
  params.tracking.enabled = true;
  TerrainPipeline pipeline(shippedModel(), params);
  FrameResult result;
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(3, 2), cv::Size(24, 24)}) {
    const auto intrinsics =
        common::CameraIntrinsics::fromFieldOfView(size.width, size.height, 50.0);
    for (int frame = 0; frame < 3; ++frame) {
      const cv::Mat image = texturedFrame(size.width, size.height, CV_8UC1, frame);
      pipeline.process(image, 1.0 + frame / 30.0 + size.area(), intrinsics, result);
      expectValidResult(image, result);
      EXPECT_TRUE(result.tracking.odom_T_camera.matrix().allFinite());
    }
    pipeline.resetTracking();
  }
}

TEST(TerrainPipelineInputs, ViewIntoALargerImageGivesTheSameResultAsItsCopy) {
  // A frame whose row step is larger than its width (a ROI, or a driver's padded rows).
  const cv::Mat large = texturedFrame(900, 700, CV_16UC1, 11);
  const cv::Mat view = large(cv::Rect(123, 45, 641, 481));
  ASSERT_FALSE(view.isContinuous());
  TerrainPipeline a(shippedModel()), b(shippedModel());
  FrameResult from_view, from_copy;
  a.process(view, from_view);
  b.process(view.clone(), from_copy);
  expectValidResult(view, from_view);
  ASSERT_EQ(from_view.keypoints.size(), from_copy.keypoints.size());
  EXPECT_GT(from_view.keypoints.size(), 50u);
  EXPECT_EQ(cv::norm(from_view.segmentation.labels, from_copy.segmentation.labels, cv::NORM_INF),
            0.0);
}

TEST(TerrainPipelineInputs, FramesLargerThan4KAreProcessed) {
  TerrainPipeline pipeline(shippedModel());
  FrameResult result;
  for (const cv::Size size : {cv::Size(4096, 2160), cv::Size(5000, 3000)}) {
    for (int type : {CV_8UC1, CV_16UC1}) {
      SCOPED_TRACE(cv::typeToString(type) + " " + std::to_string(size.width) + "x" +
                   std::to_string(size.height));
      const cv::Mat image = texturedFrame(size.width, size.height, type, 3);
      pipeline.process(image, result);
      expectValidResult(image, result);
      EXPECT_GT(result.keypoints.size(), 500u);
      // Features across the whole frame, not only in a corner (no index overflow).
      float max_x = 0, max_y = 0;
      for (const auto& k : result.keypoints) {
        max_x = std::max(max_x, k.pt.x);
        max_y = std::max(max_y, k.pt.y);
      }
      EXPECT_GT(max_x, 0.9f * size.width);
      EXPECT_GT(max_y, 0.9f * size.height);
      EXPECT_GT(cv::countNonZero(result.segmentation.labels), image.total() / 2) << kStaleModel;
    }
  }
}

TEST(TerrainPipelineInputs, RefusedFrameDoesNotDisturbTheNextOne) {
  const cv::Mat good = texturedFrame(320, 256, CV_16UC1, 21);
  TerrainPipeline fresh(shippedModel()), disturbed(shippedModel());
  FrameResult expected, result;
  fresh.process(good, expected);
  EXPECT_NE(refusal(disturbed, cv::Mat()), "accepted");
  EXPECT_NE(refusal(disturbed, cv::Mat(256, 320, CV_32FC1, cv::Scalar(0.5))), "accepted");
  disturbed.process(good, result);
  ASSERT_EQ(result.keypoints.size(), expected.keypoints.size());
  EXPECT_EQ(cv::norm(result.segmentation.labels, expected.segmentation.labels, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(result.memberships, expected.memberships, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace ir_terrain::pipeline
