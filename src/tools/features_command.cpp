// `ir_terrain features`: U-SURF keypoints and descriptors of one image.
#include <chrono>
#include <cstdio>

#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "feature_options.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/features/surf_scale.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/visualization/contact_sheet.h"

namespace ir_terrain::tools {

int runFeatures(const Arguments& args) {
  ArgumentParser p("features",
                   "Detects and describes U-SURF features of an image. --out writes an OpenCV\n"
                   "FileStorage with 'keypoints' (pt, size = filter size, response, class_id =\n"
                   "sign of the Laplacian) and 'descriptors' (CV_32F, one row per keypoint).");
  p.addOption("image", "8- or 16-bit grayscale (or colour) image", "");
  p.addOption("out", "FileStorage file to write (.yml, .xml, .json)", "", true);
  p.addOption("draw", "PNG with the keypoints drawn on the image", "", true);
  addFeatureOptions(p, terrainFeatureDefaults());
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }
  const features::USurfParams params = readFeatureOptions(p);
  const std::string path = p.get("image");
  const cv::Mat image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (image.empty()) throw common::InvalidInput(path + ": missing or not a readable image");

  features::USurf usurf(params);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  const auto start = std::chrono::steady_clock::now();
  usurf.detectAndDescribe(image, keypoints, descriptors);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("features: %zu keypoints, %d-value descriptors, %.1f ms (%dx%d)\n", keypoints.size(),
              descriptors.cols, ms, image.cols, image.rows);
  if (p.has("out")) {
    cv::FileStorage fs(p.get("out"), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw common::FileFormatError(p.get("out") + ": cannot be written");
    cv::write(fs, "keypoints", keypoints);
    fs << "descriptors" << descriptors;
    std::printf("features: wrote %s\n", p.get("out").c_str());
  }
  if (p.has("draw")) {
    cv::Mat canvas = visualization::toDisplayBgr(image);
    for (const auto& kp : keypoints) {
      // Radius 2.5 s: the inner part of the 20 s descriptor window; colour: Laplacian sign.
      const float radius = 2.5f * features::surfScaleOfFilterSize(kp.size);
      const cv::Scalar colour = kp.class_id > 0 ? cv::Scalar(255, 160, 0) : cv::Scalar(0, 200, 255);
      cv::circle(canvas, kp.pt, std::max(1, cvRound(radius)), colour, 1, cv::LINE_AA);
    }
    if (!cv::imwrite(p.get("draw"), canvas))
      throw common::FileFormatError(p.get("draw") + ": cannot be written");
    std::printf("features: drew %s\n", p.get("draw").c_str());
  }
  return 0;
}

}  // namespace ir_terrain::tools
