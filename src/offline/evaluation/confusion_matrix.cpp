#include "ir_terrain/offline/evaluation/confusion_matrix.h"

#include <iomanip>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::offline::evaluation {

ConfusionMatrix::ConfusionMatrix(common::ClassSet classes)
    : classes_(std::move(classes)),
      counts_(static_cast<size_t>(classes_.size() + 1) * (classes_.size() + 1), 0) {}

void ConfusionMatrix::add(int truth, int predicted, std::int64_t count) {
  const int n = classes_.size();
  if (truth < 1 || truth > n) return;
  if (predicted < 0 || predicted > n) predicted = 0;
  at(truth, predicted) += count;
}

void ConfusionMatrix::addImages(const cv::Mat& truth, const cv::Mat& predicted) {
  CV_Assert(truth.type() == CV_8UC1 && predicted.type() == CV_8UC1 &&
            truth.size() == predicted.size());
  // Counted per (true class, predicted byte) first: no range check of the prediction per pixel.
  const int n = classes_.size();
  std::vector<std::int64_t> local(static_cast<size_t>(n + 1) * 256, 0);
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* t = truth.ptr<std::uint8_t>(r);
    const std::uint8_t* p = predicted.ptr<std::uint8_t>(r);
    for (int c = 0; c < truth.cols; ++c) {
      if (t[c] >= 1 && t[c] <= n) ++local[t[c] * 256 + p[c]];
    }
  }
  for (int t = 1; t <= classes_.size(); ++t) {
    for (int p = 0; p < 256; ++p) {
      if (local[t * 256 + p]) add(t, p, local[t * 256 + p]);
    }
  }
}

void ConfusionMatrix::merge(const ConfusionMatrix& other) {
  if (other.classes_.size() != classes_.size()) {
    throw common::InvalidInput("confusion matrices of " + std::to_string(classes_.size()) +
                               " and " + std::to_string(other.classes_.size()) +
                               " classes cannot be merged");
  }
  for (size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
}

std::int64_t ConfusionMatrix::count(int truth, int predicted) const {
  if (truth < 0 || truth >= size() || predicted < 0 || predicted >= size()) return 0;
  return at(truth, predicted);
}

std::int64_t ConfusionMatrix::rowTotal(int truth) const {
  std::int64_t n = 0;
  for (int p = 0; p < size(); ++p) n += at(truth, p);
  return n;
}

std::int64_t ConfusionMatrix::total() const {
  std::int64_t n = 0;
  for (auto v : counts_) n += v;
  return n;
}

double ConfusionMatrix::accuracy() const {
  std::int64_t correct = 0;
  for (int c = 1; c < size(); ++c) correct += at(c, c);
  const auto n = total();
  return n ? static_cast<double>(correct) / n : 0.0;
}

double ConfusionMatrix::recall(int truth) const {
  if (truth < 1 || truth >= size()) return 0.0;
  const std::int64_t n = rowTotal(truth);
  return n ? static_cast<double>(at(truth, truth)) / n : 0.0;
}

std::string ConfusionMatrix::format() const {
  const std::vector<std::string> names = classes_.names();
  std::ostringstream out;
  out << std::setw(14) << "truth \\ pred" << std::setw(18) << "unknown";
  for (const auto& n : names) out << std::setw(18) << n;
  out << "\n";
  for (int t = 1; t < size(); ++t) {
    const std::int64_t row = rowTotal(t);
    out << std::setw(14) << names[t - 1];
    for (int p = 0; p < size(); ++p) {
      std::ostringstream cell;
      cell << at(t, p) << " (" << std::fixed << std::setprecision(1)
           << (row ? 100.0 * at(t, p) / row : 0.0) << "%)";
      out << std::setw(18) << cell.str();
    }
    out << "\n";
  }
  return out.str();
}

cv::Mat ConfusionMatrix::draw(const std::string& title, int cell_px) const {
  const std::vector<std::string> names = classes_.names();
  const int left = 90, top = 70;
  cv::Mat img(top + (size() - 1) * cell_px + 40, left + size() * cell_px + 20, CV_8UC3,
              cv::Scalar(255, 255, 255));
  cv::putText(img, title, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  for (int p = 0; p < size(); ++p) {
    cv::putText(img, p ? names[p - 1] : "unknown", {left + p * cell_px + 8, top - 10},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (int t = 1; t < size(); ++t) {
    const std::int64_t row = rowTotal(t);
    const int y = top + (t - 1) * cell_px;
    cv::putText(img, names[t - 1], {8, y + cell_px / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (int p = 0; p < size(); ++p) {
      const double share = row ? static_cast<double>(at(t, p)) / row : 0.0;
      const int shade = static_cast<int>(255 * (1 - share));
      const cv::Rect cell(left + p * cell_px, y, cell_px - 2, cell_px - 2);
      cv::rectangle(img, cell, cv::Scalar(255, shade, shade), cv::FILLED);
      std::ostringstream text;
      text << std::fixed << std::setprecision(1) << 100 * share << "%";
      const cv::Scalar ink = share > 0.5 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0);
      cv::putText(img, text.str(), {cell.x + 10, cell.y + cell_px / 2}, cv::FONT_HERSHEY_SIMPLEX,
                  0.5, ink, 1, cv::LINE_AA);
      cv::putText(img, std::to_string(at(t, p)), {cell.x + 10, cell.y + cell_px / 2 + 20},
                  cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, "rows: true class, columns: predicted", {10, img.rows - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  return img;
}

}  // namespace ir_terrain::offline::evaluation
