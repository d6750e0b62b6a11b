#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {
namespace {

TEST(CameraIntrinsics, CroppedRowsMoveThePrincipalPointWithThem) {
  CameraIntrinsics boson = CameraIntrinsics::fromFieldOfView(640, 514, 50.0);
  boson.cy = 258.0;
  const CameraIntrinsics k = boson.withRowsCropped(2, 0);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 512);
  EXPECT_DOUBLE_EQ(k.cy, 256.0);
  EXPECT_DOUBLE_EQ(k.cx, boson.cx);
  EXPECT_DOUBLE_EQ(k.fx, boson.fx);
  EXPECT_DOUBLE_EQ(k.fy, boson.fy);
  // A point projects to the same scene ray: row v of the cropped image is row v + 2 of the frame.
  const Eigen::Vector3d p(0.3, -0.2, 4.0);
  Eigen::Vector2d full, cropped;
  ASSERT_TRUE(boson.project(p, &full));
  ASSERT_TRUE(k.project(p, &cropped));
  EXPECT_NEAR(cropped.y(), full.y() - 2.0, 1e-12);
  EXPECT_NEAR(cropped.x(), full.x(), 1e-12);
  k.validate();

  const CameraIntrinsics bottom = boson.withRowsCropped(0, 2);
  EXPECT_EQ(bottom.height, 512);
  EXPECT_DOUBLE_EQ(bottom.cy, boson.cy);
}

TEST(CameraIntrinsics, CroppingEveryRowIsRefusedWithTheCounts) {
  const CameraIntrinsics k = CameraIntrinsics::fromFieldOfView(160, 120, 57.0);
  for (const auto& [top, bottom] : {std::pair{60, 60}, std::pair{-1, 0}, std::pair{0, 200}}) {
    try {
      (void)k.withRowsCropped(top, bottom);
      ADD_FAILURE() << "cropping " << top << " and " << bottom << " rows was taken";
    } catch (const InvalidParameter& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::to_string(top) + ", " + std::to_string(bottom)), std::string::npos)
          << what;
      EXPECT_NE(what.find("120 rows"), std::string::npos) << what;
    }
  }
}

// A wide thermal lens as OpenCV's calibration fits one: strong barrel distortion, a little
// tangential.
CameraIntrinsics wideLens() {
  CameraIntrinsics k = CameraIntrinsics::fromFieldOfView(640, 512, 60.0);
  k.distortion = {-0.32, 0.12, 0.0015, -0.001, -0.02};
  return k;
}

std::vector<cv::Point2f> pixelGrid(const CameraIntrinsics& k, int step) {
  std::vector<cv::Point2f> grid;
  for (int v = 0; v < k.height; v += step) {
    for (int u = 0; u < k.width; u += step) grid.emplace_back(u, v);
  }
  grid.emplace_back(k.width - 1, k.height - 1);  // the far corner, where distortion is largest
  return grid;
}

TEST(CameraIntrinsics, UndistortedPixelsDistortBackToTheImageToAThousandthOfAPixel) {
  const CameraIntrinsics k = wideLens();
  ASSERT_TRUE(k.distorted());
  k.validate();
  const std::vector<cv::Point2f> image = pixelGrid(k, 16);
  std::vector<cv::Point2f> ideal, back;
  k.toIdealPixels(image, ideal);
  k.toImagePixels(ideal, back);
  ASSERT_EQ(back.size(), image.size());
  double worst = 0, corner_shift = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    ASSERT_TRUE(std::isfinite(back[i].x) && std::isfinite(back[i].y)) << image[i];
    worst = std::max(worst, cv::norm(back[i] - image[i]));
  }
  corner_shift = cv::norm(ideal.back() - image.back());
  EXPECT_LT(worst, 1e-3) << "round trip image -> ideal -> image";
  // Barrel distortion pulls the corners in: their ideal pixels lie further out.
  EXPECT_GT(corner_shift, 20.0);
  EXPECT_GT(ideal.back().x, image.back().x);
  EXPECT_GT(ideal.back().y, image.back().y);
  // The ideal pixels are those of the pinhole: the ray through an ideal pixel projects back to it.
  const Eigen::Vector3d ray = k.ray(ideal.back().x, ideal.back().y);
  Eigen::Vector2d uv;
  ASSERT_TRUE(k.project(ray, &uv));
  EXPECT_NEAR(uv.x(), ideal.back().x, 1e-3);
  EXPECT_NEAR(uv.y(), ideal.back().y, 1e-3);
}

TEST(CameraIntrinsics, WithoutDistortionPixelsAreTheirOwnIdealPixels) {
  CameraIntrinsics k = wideLens();
  k.distortion.assign(5, 0.0);
  EXPECT_FALSE(k.distorted());
  k.distortion_model = "equidistant";  // no coefficient: nothing to apply, any name
  k.validate();
  const std::vector<cv::Point2f> image = pixelGrid(k, 64);
  std::vector<cv::Point2f> ideal, back;
  k.toIdealPixels(image, ideal);
  k.toImagePixels(ideal, back);
  EXPECT_EQ(ideal, image);
  EXPECT_EQ(back, image);
  k.distortion.clear();
  EXPECT_FALSE(k.distorted());
}

TEST(CameraIntrinsics, PointsWhereTheLensFoldsBackLandNowhere) {
  // Far outside the image the polynomial turns round: r (1 + k1 r^2 + ...) falls again, and a
  // prediction twice the image's width out would land inside the image.
  const CameraIntrinsics k = wideLens();
  const double x = 2.1;  // normalised, on the principal row
  const std::vector<cv::Point2f> ideal = {{static_cast<float>(k.cx + k.fx * x), float(k.cy)},
                                          {static_cast<float>(k.cx + 100), float(k.cy + 50)}};
  std::vector<cv::Point2f> image;
  k.toImagePixels(ideal, image);
  ASSERT_EQ(image.size(), 2u);
  EXPECT_TRUE(std::isnan(image[0].x) && std::isnan(image[0].y)) << image[0];
  EXPECT_TRUE(std::isfinite(image[1].x) && std::isfinite(image[1].y)) << image[1];
  // What the fold gives without the check (plumb_bob with y = 0): a column inside the image.
  const auto& d = k.distortion;
  const double r2 = x * x;
  const double folded =
      k.cx + k.fx * (x * (1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2) + 3 * d[3] * r2);
  EXPECT_GT(folded, 0.0) << "the lens of this test no longer folds back into the image";
  EXPECT_LT(folded, k.width) << "the lens of this test no longer folds back into the image";
}

TEST(CameraIntrinsics, DistortionItCannotApplyIsRefusedByName) {
  CameraIntrinsics k = wideLens();
  k.distortion_model = "equidistant";
  k.distortion = {0.1, 0.01, 0.0, 0.0};
  auto message = [&] {
    try {
      k.validate();
    } catch (const InvalidParameter& e) {
      return std::string(e.what());
    }
    return std::string("(taken)");
  };
  EXPECT_NE(message().find("'equidistant' with 4 coefficients"), std::string::npos) << message();
  EXPECT_NE(message().find("plumb_bob, rational_polynomial"), std::string::npos) << message();
  k.distortion_model = "plumb_bob";
  k.distortion = {0.1, 0.01, 0.0};
  EXPECT_NE(message().find("4 or 5 coefficients"), std::string::npos) << message();
  k.distortion_model = "rational_polynomial";
  k.distortion = {0.1, 0.01, 0.0, 0.0, 0.0};
  EXPECT_NE(message().find("8 coefficients"), std::string::npos) << message();
  k.distortion = {0.1, 0.01, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0};
  EXPECT_EQ(message(), "(taken)");
  k.distortion[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message().find("distortion[1]"), std::string::npos) << message();
}

TEST(CameraIntrinsics, CameraYamlKeepsTheDistortion) {
  const CameraIntrinsics k = wideLens();
  const std::string path = testing::TempDir() + "wide_lens.yaml";
  writeCameraYaml(path, k);
  const CameraIntrinsics read = readCameraYaml(path);
  EXPECT_EQ(read.distortion_model, "plumb_bob");
  ASSERT_EQ(read.distortion.size(), 5u);
  for (size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(read.distortion[i], k.distortion[i]) << i;
}

}  // namespace
}  // namespace ir_terrain::common
