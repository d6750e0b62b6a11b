#include "ir_terrain/offline/evaluation/segmentation_evaluation.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/visualization/contact_sheet.h"

namespace ir_terrain::offline::evaluation {

ImageScore scoreSegmentation(const cv::Mat& truth, const cv::Mat& predicted) {
  if (truth.type() != CV_8UC1 || predicted.type() != CV_8UC1 || truth.size() != predicted.size()) {
    throw common::InvalidInput(
        "scoreSegmentation: truth and prediction must be CV_8UC1 of one size");
  }
  long labelled = 0, covered = 0, wrong = 0, wrong_covered = 0;
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* t = truth.ptr<std::uint8_t>(r);
    const std::uint8_t* p = predicted.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      if (t[c] == 0) continue;
      ++labelled;
      const bool known = p[c] != 0;
      covered += known;
      if (p[c] != t[c]) {
        ++wrong;
        wrong_covered += known;
      }
    }
  }
  ImageScore s;
  s.labelled_pixels = labelled;
  if (labelled > 0) {
    s.error = static_cast<double>(wrong) / labelled;
    s.coverage = static_cast<double>(covered) / labelled;
  }
  s.covered_error = covered > 0 ? static_cast<double>(wrong_covered) / covered : 0.0;
  return s;
}

ErrorStatistics summarizeScores(const std::vector<ImageScore>& scores) {
  ErrorStatistics st;
  st.images = static_cast<int>(scores.size());
  if (scores.empty()) return st;
  st.min = 100.0;
  for (const auto& s : scores) {
    st.mean += 100 * s.error;
    st.min = std::min(st.min, 100 * s.error);
    st.max = std::max(st.max, 100 * s.error);
    st.coverage += 100 * s.coverage;
    st.covered_error += 100 * s.covered_error;
  }
  st.mean /= st.images;
  st.coverage /= st.images;
  st.covered_error /= st.images;
  if (st.images > 1) {
    double ss = 0;
    for (const auto& s : scores) ss += std::pow(100 * s.error - st.mean, 2);
    st.std = std::sqrt(ss / (st.images - 1));
  }
  return st;
}

cv::Mat drawSegmentationComparison(const cv::Mat& image, const cv::Mat& truth,
                                   const cv::Mat& predicted, const common::ClassSet& classes,
                                   const std::string& caption) {
  const int w = image.cols, h = image.rows, bar = 24;
  cv::Mat out(h + bar, 3 * w, CV_8UC3, cv::Scalar(40, 40, 40));
  ir_terrain::visualization::toDisplayBgr(image).copyTo(out(cv::Rect(0, bar, w, h)));
  ir_terrain::visualization::colorizeLabels(truth, classes).copyTo(out(cv::Rect(w, bar, w, h)));
  ir_terrain::visualization::overlayLabels(image, predicted, classes, 0.6)
      .copyTo(out(cv::Rect(2 * w, bar, w, h)));
  const char* titles[3] = {"image", "ground truth", "prediction (grey: unknown)"};
  for (int i = 0; i < 3; ++i) {
    cv::putText(out, titles[i], {i * w + 6, 17}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
  cv::putText(out, caption, {3 * w - 8 - 8 * static_cast<int>(caption.size()), 17},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  return out;
}

}  // namespace ir_terrain::offline::evaluation
