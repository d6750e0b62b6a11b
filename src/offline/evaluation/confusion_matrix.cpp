#include "ir_terrain/offline/evaluation/confusion_matrix.h"

#include <iomanip>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace ir_terrain::offline::evaluation {

void ConfusionMatrix::add(int truth, int predicted, std::int64_t count) {
  if (truth < 1 || truth > common::kNumClasses) return;
  if (predicted < 0 || predicted > common::kNumClasses) predicted = 0;
  counts_[truth][predicted] += count;
}

void ConfusionMatrix::addImages(const cv::Mat& truth, const cv::Mat& predicted) {
  CV_Assert(truth.type() == CV_8UC1 && predicted.type() == CV_8UC1 &&
            truth.size() == predicted.size());
  std::array<std::array<std::int64_t, 256>, common::kNumClasses + 1> local{};
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* t = truth.ptr<std::uint8_t>(r);
    const std::uint8_t* p = predicted.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      if (t[c] >= 1 && t[c] <= common::kNumClasses) ++local[t[c]][p[c]];
    }
  }
  for (int t = 1; t <= common::kNumClasses; ++t) {
    for (int p = 0; p < 256; ++p) {
      if (local[t][p]) add(t, p, local[t][p]);
    }
  }
}

void ConfusionMatrix::merge(const ConfusionMatrix& other) {
  for (int t = 0; t <= common::kNumClasses; ++t) {
    for (int p = 0; p <= common::kNumClasses; ++p) counts_[t][p] += other.counts_[t][p];
  }
}

std::int64_t ConfusionMatrix::total() const {
  std::int64_t n = 0;
  for (const auto& row : counts_) {
    for (auto v : row) n += v;
  }
  return n;
}

double ConfusionMatrix::accuracy() const {
  std::int64_t correct = 0;
  for (int c = 1; c <= common::kNumClasses; ++c) correct += counts_[c][c];
  const auto n = total();
  return n ? static_cast<double>(correct) / n : 0.0;
}

double ConfusionMatrix::recall(int truth) const {
  std::int64_t n = 0;
  for (auto v : counts_[truth]) n += v;
  return n ? static_cast<double>(counts_[truth][truth]) / n : 0.0;
}

std::string ConfusionMatrix::format() const {
  const auto& names = common::terrainClassNames();
  std::ostringstream out;
  out << std::setw(14) << "truth \\ pred" << std::setw(18) << "unknown";
  for (const auto& n : names) out << std::setw(18) << n;
  out << "\n";
  for (int t = 1; t <= common::kNumClasses; ++t) {
    std::int64_t row = 0;
    for (auto v : counts_[t]) row += v;
    out << std::setw(14) << names[t - 1];
    for (int p = 0; p <= common::kNumClasses; ++p) {
      std::ostringstream cell;
      cell << counts_[t][p] << " (" << std::fixed << std::setprecision(1)
           << (row ? 100.0 * counts_[t][p] / row : 0.0) << "%)";
      out << std::setw(18) << cell.str();
    }
    out << "\n";
  }
  return out.str();
}

cv::Mat ConfusionMatrix::draw(const std::string& title, int cell_px) const {
  const auto& names = common::terrainClassNames();
  const int left = 90, top = 70;
  cv::Mat img(top + common::kNumClasses * cell_px + 40,
              left + (common::kNumClasses + 1) * cell_px + 20, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(img, title, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  for (int p = 0; p <= common::kNumClasses; ++p) {
    cv::putText(img, p ? names[p - 1] : "unknown", {left + p * cell_px + 8, top - 10},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (int t = 1; t <= common::kNumClasses; ++t) {
    std::int64_t row = 0;
    for (auto v : counts_[t]) row += v;
    const int y = top + (t - 1) * cell_px;
    cv::putText(img, names[t - 1], {8, y + cell_px / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (int p = 0; p <= common::kNumClasses; ++p) {
      const double share = row ? static_cast<double>(counts_[t][p]) / row : 0.0;
      const int shade = static_cast<int>(255 * (1 - share));
      const cv::Rect cell(left + p * cell_px, y, cell_px - 2, cell_px - 2);
      cv::rectangle(img, cell, cv::Scalar(255, shade, shade), cv::FILLED);
      std::ostringstream text;
      text << std::fixed << std::setprecision(1) << 100 * share << "%";
      const cv::Scalar ink = share > 0.5 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0);
      cv::putText(img, text.str(), {cell.x + 10, cell.y + cell_px / 2}, cv::FONT_HERSHEY_SIMPLEX,
                  0.5, ink, 1, cv::LINE_AA);
      cv::putText(img, std::to_string(counts_[t][p]), {cell.x + 10, cell.y + cell_px / 2 + 20},
                  cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, "rows: true class, columns: predicted", {10, img.rows - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  return img;
}

}  // namespace ir_terrain::offline::evaluation
