#include "ir_terrain/offline/training/class_separation.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/descriptor_index.h"

namespace ir_terrain::offline::training {

namespace {

// Indices of the rows of class `label` in `member`, at most `cap` of them (seeded sample).
std::vector<int> sampleClass(const std::vector<int>& labels, const std::vector<bool>& member,
                             int label, int cap, std::mt19937& rng) {
  std::vector<int> rows;
  for (size_t i = 0; i < labels.size(); ++i) {
    if (member[i] && labels[i] == label) rows.push_back(static_cast<int>(i));
  }
  if (cap > 0 && static_cast<int>(rows.size()) > cap) {
    // Partial Fisher-Yates with the generator's raw output, so the sample is the same on
    // every platform (std::shuffle's use of the generator is implementation-defined).
    for (int i = 0; i < cap; ++i) {
      const int j = i + static_cast<int>(rng() % (rows.size() - i));
      std::swap(rows[i], rows[j]);
    }
    rows.resize(cap);
    std::sort(rows.begin(), rows.end());
  }
  return rows;
}

cv::Mat gather(const cv::Mat& descriptors, const std::vector<int>& rows) {
  cv::Mat out(static_cast<int>(rows.size()), descriptors.cols, CV_64F);
  for (size_t i = 0; i < rows.size(); ++i) {
    descriptors.row(rows[i]).convertTo(out.row(static_cast<int>(i)), CV_64F);
  }
  return out;
}

// Mean Euclidean distance over all pairs (a in A, b in B); over a != b when `same`.
double meanPairDistance(const cv::Mat& A, const cv::Mat& B, bool same) {
  if (A.rows == 0 || B.rows == 0 || (same && A.rows < 2)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  cv::Mat na, nb;
  cv::reduce(A.mul(A), na, 1, cv::REDUCE_SUM);
  cv::reduce(B.mul(B), nb, 1, cv::REDUCE_SUM);
  double total = 0;
  const int block = 512;  // bounds the distance matrix held at once
  for (int r0 = 0; r0 < A.rows; r0 += block) {
    const int r1 = std::min(A.rows, r0 + block);
    cv::Mat dot;
    cv::gemm(A.rowRange(r0, r1), B, 1.0, cv::noArray(), 0.0, dot, cv::GEMM_2_T);
    for (int i = r0; i < r1; ++i) {
      const double* d = dot.ptr<double>(i - r0);
      const double ai = na.at<double>(i);
      for (int j = 0; j < B.rows; ++j) {
        if (same && i == j) continue;
        total += std::sqrt(std::max(0.0, ai + nb.at<double>(j) - 2 * d[j]));
      }
    }
  }
  const double pairs = same ? double(A.rows) * (A.rows - 1) : double(A.rows) * B.rows;
  return total / pairs;
}

SeparationTable tableFor(const std::string& name, const TrainingSet& set,
                         const std::vector<bool>& member, const SeparationParams& params) {
  const int n = set.classes.size();
  SeparationTable t;
  t.subset = name;
  t.size.assign(n, 0);
  t.distance.assign(n, std::vector<double>(n, 0.0));
  std::mt19937 rng(params.seed);
  std::vector<cv::Mat> samples(n);
  for (int c = 0; c < n; ++c) {
    for (size_t i = 0; i < set.labels.size(); ++i) {
      if (member[i] && set.labels[i] == c + 1) ++t.size[c];
    }
    samples[c] = gather(set.descriptors,
                        sampleClass(set.labels, member, c + 1, params.max_samples_per_class, rng));
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a; b < n; ++b) {
      t.distance[a][b] = t.distance[b][a] = meanPairDistance(samples[a], samples[b], a == b);
    }
  }
  return t;
}

}  // namespace

int SeparationTable::total() const {
  return std::accumulate(size.begin(), size.end(), 0);
}

SeparationAnalysis analyzeSeparation(const TrainingSet& set, const SeparationParams& params) {
  if (set.size() < 3) throw common::InvalidInput("class separation needs at least 3 features");
  SeparationAnalysis out;
  out.classes = set.classes;
  out.members.push_back(std::vector<bool>(set.size(), true));
  out.tables.push_back(tableFor("all", set, out.members.back(), params));
  learning::DescriptorIndex index;
  index.build(set.descriptors);
  for (int k : params.dense_k) {
    const std::vector<int> same =
        learning::countSameClassNeighbours(index, set.descriptors, set.labels, k);
    std::vector<bool> dense(set.size()), rest(set.size());
    for (int i = 0; i < set.size(); ++i) {
      dense[i] = same[i] == k;
      rest[i] = !dense[i];
    }
    out.members.push_back(dense);
    out.tables.push_back(tableFor("dense" + std::to_string(k), set, dense, params));
    out.members.push_back(rest);
    out.tables.push_back(tableFor("rest" + std::to_string(k), set, rest, params));
  }
  cv::PCA pca(set.descriptors, cv::noArray(), cv::PCA::DATA_AS_ROW, 2);
  out.projection = pca.project(set.descriptors);
  cv::Mat centred;
  cv::Mat mean_row;
  cv::repeat(pca.mean, set.size(), 1, mean_row);
  cv::subtract(set.descriptors, mean_row, centred, cv::noArray(), CV_64F);
  const double total_variance = cv::sum(centred.mul(centred))[0] / set.size();
  for (int c = 0; c < 2 && c < pca.eigenvalues.rows; ++c) {
    out.explained_variance[c] = pca.eigenvalues.at<float>(c) / total_variance;
  }
  return out;
}

std::string formatSeparationTables(const SeparationAnalysis& analysis) {
  const std::vector<std::string> names = analysis.classes.names();
  const int n = analysis.classes.size();
  std::ostringstream out;
  out << std::fixed << std::setprecision(4);
  for (const auto& t : analysis.tables) {
    out << "subset " << t.subset << ": " << t.total() << " features (";
    for (int c = 0; c < n; ++c) out << (c ? ", " : "") << names[c] << " " << t.size[c];
    out << ")\n  mean distance " << std::setw(8) << "";
    for (int c = 0; c < n; ++c) out << std::setw(10) << names[c];
    out << "\n";
    for (int a = 0; a < n; ++a) {
      out << "  " << std::setw(21) << std::left << names[a] << std::right;
      for (int b = 0; b < n; ++b) out << std::setw(10) << t.distance[a][b];
      out << "\n";
    }
  }
  out << "PCA: the first two components explain " << std::setprecision(1)
      << 100 * analysis.explained_variance[0] << "% and " << 100 * analysis.explained_variance[1]
      << "% of the variance\n";
  return out.str();
}

std::string separationCsv(const SeparationAnalysis& analysis) {
  const std::vector<std::string> names = analysis.classes.names();
  const int n = analysis.classes.size();
  std::ostringstream out;
  out << "subset,class_a,class_b,size_a,size_b,mean_distance\n" << std::setprecision(6);
  for (const auto& t : analysis.tables) {
    for (int a = 0; a < n; ++a) {
      for (int b = a; b < n; ++b) {
        out << t.subset << "," << names[a] << "," << names[b] << "," << t.size[a] << ","
            << t.size[b] << "," << t.distance[a][b] << "\n";
      }
    }
  }
  return out.str();
}

cv::Mat drawPcaScatter(const SeparationAnalysis& analysis, size_t table_index,
                       const std::vector<int>& labels, int size_px) {
  CV_Assert(table_index < analysis.tables.size());
  const cv::Mat& p = analysis.projection;
  const std::vector<bool>& member = analysis.members[table_index];
  // Axes span the whole set's projection, so the plots of all subsets share one scale.
  double x0, x1, y0, y1;
  cv::minMaxLoc(p.col(0), &x0, &x1);
  cv::minMaxLoc(p.col(1), &y0, &y1);
  const int margin = 50;
  cv::Mat img(size_px, size_px, CV_8UC3, cv::Scalar(255, 255, 255));
  auto to_px = [&](float x, float y) {
    return cv::Point(
        margin + static_cast<int>((x - x0) / (x1 - x0 + 1e-12) * (size_px - 2 * margin)),
        size_px - margin - static_cast<int>((y - y0) / (y1 - y0 + 1e-12) * (size_px - 2 * margin)));
  };
  cv::rectangle(img, {margin, margin}, {size_px - margin, size_px - margin}, cv::Scalar(0, 0, 0));
  // Points go in feature order, which mixes the classes, so no class hides the others just by
  // being drawn last.
  for (int i = 0; i < p.rows; ++i) {
    if (!member[i]) continue;
    const cv::Vec3b c = analysis.classes.color(labels[i]);
    cv::circle(img, to_px(p.at<float>(i, 0), p.at<float>(i, 1)), 1, cv::Scalar(c[0], c[1], c[2]),
               cv::FILLED);
  }
  const SeparationTable& t = analysis.tables[table_index];
  std::ostringstream title;
  title << "PCA of U-SURF descriptors, subset " << t.subset << " (" << t.total() << " features)";
  cv::putText(img, title.str(), {margin, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  std::ostringstream axes;
  axes << std::fixed << std::setprecision(1) << "PC1 (" << 100 * analysis.explained_variance[0]
       << "% var.)   PC2 (" << 100 * analysis.explained_variance[1] << "% var.)";
  cv::putText(img, axes.str(), {margin, size_px - 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // Legend on a white box, over the points.
  const int n = analysis.classes.size();
  cv::rectangle(img, {size_px - margin - 125, margin + 5},
                {size_px - margin - 5, margin + 15 + 20 * n}, cv::Scalar(255, 255, 255),
                cv::FILLED);
  cv::rectangle(img, {size_px - margin - 125, margin + 5},
                {size_px - margin - 5, margin + 15 + 20 * n}, cv::Scalar(0, 0, 0));
  for (int c = 0; c < n; ++c) {
    const cv::Vec3b col = analysis.classes.color(c + 1);
    const cv::Point at(size_px - margin - 110, margin + 20 + 20 * c);
    cv::circle(img, at, 5, cv::Scalar(col[0], col[1], col[2]), cv::FILLED);
    cv::putText(img, analysis.classes.name(c + 1), at + cv::Point(12, 5), cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return img;
}

}  // namespace ir_terrain::offline::training
