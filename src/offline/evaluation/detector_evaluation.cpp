#include "ir_terrain/offline/evaluation/detector_evaluation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <tuple>

#include <opencv2/features2d.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::offline::evaluation {

namespace {

bool project(const cv::Matx33d& H, const cv::Point2f& p, cv::Point2d& q) {
  const double x = H(0, 0) * p.x + H(0, 1) * p.y + H(0, 2);
  const double y = H(1, 0) * p.x + H(1, 1) * p.y + H(1, 2);
  const double w = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  if (!(std::abs(w) > 1e-12)) return false;
  q = {x / w, y / w};
  return std::isfinite(q.x) && std::isfinite(q.y);
}

// Inside the image area, pixel centres at integer coordinates.
bool inside(const cv::Point2d& q, cv::Size size) {
  return q.x >= -0.5 && q.y >= -0.5 && q.x <= size.width - 0.5 && q.y <= size.height - 0.5;
}

}  // namespace

RepeatabilityResult repeatability(const std::vector<cv::KeyPoint>& keypoints1,
                                  const std::vector<cv::KeyPoint>& keypoints2, const cv::Matx33d& H,
                                  cv::Size size1, cv::Size size2, double tol_px) {
  if (!(tol_px > 0.0))
    common::failParameter("repeatability: tol_px", common::formatValue(tol_px), "must be > 0");
  bool ok = false;
  const cv::Matx33d Hinv = H.inv(cv::DECOMP_LU, &ok);
  if (!ok || !(std::abs(cv::determinant(H)) > 1e-15))
    throw common::InvalidParameter("repeatability: the homography is singular");

  std::vector<cv::Point2d> mapped1;  // H p1 for p1 in the overlap
  for (const cv::KeyPoint& kp : keypoints1) {
    cv::Point2d q;
    if (project(H, kp.pt, q) && inside(q, size2)) mapped1.push_back(q);
  }
  std::vector<cv::Point2d> points2;
  for (const cv::KeyPoint& kp : keypoints2) {
    cv::Point2d q;
    if (project(Hinv, kp.pt, q) && inside(q, size1)) points2.emplace_back(kp.pt.x, kp.pt.y);
  }
  RepeatabilityResult result;
  result.points1_in_overlap = static_cast<int>(mapped1.size());
  result.points2_in_overlap = static_cast<int>(points2.size());
  if (mapped1.empty() || points2.empty()) return result;

  // Candidate pairs within tolerance; points2 sorted by x for a sweep.
  std::vector<int> order(points2.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return points2[a].x < points2[b].x; });
  std::vector<double> xs(order.size());
  for (size_t i = 0; i < order.size(); ++i) xs[i] = points2[order[i]].x;
  std::vector<std::tuple<double, int, int>> pairs;
  const double tol2 = tol_px * tol_px;
  for (size_t i = 0; i < mapped1.size(); ++i) {
    const cv::Point2d& q = mapped1[i];
    auto it = std::lower_bound(xs.begin(), xs.end(), q.x - tol_px);
    for (size_t k = static_cast<size_t>(it - xs.begin()); k < xs.size() && xs[k] <= q.x + tol_px;
         ++k) {
      const cv::Point2d& p = points2[order[k]];
      const double d2 = (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y);
      if (d2 <= tol2) pairs.emplace_back(d2, static_cast<int>(i), order[k]);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<char> used1(mapped1.size(), 0), used2(points2.size(), 0);
  for (const auto& [d2, i, k] : pairs) {
    (void)d2;
    if (used1[i] || used2[k]) continue;
    used1[i] = used2[k] = 1;
    ++result.correspondences;
  }
  result.repeatability = static_cast<double>(result.correspondences) /
                         std::min(result.points1_in_overlap, result.points2_in_overlap);
  return result;
}

namespace {

std::vector<cv::DMatch> matchImpl(const cv::Mat& desc1, const cv::Mat& desc2, float max_distance,
                                  float ratio, const cv::Mat& mask) {
  if (!(ratio >= 0.0f && ratio <= 1.0f))
    common::failParameter("matchDescriptors: ratio", common::formatValue(ratio),
                          "must be in [0, 1] (0 or 1 = no ratio test)");
  std::vector<cv::DMatch> out;
  if (desc1.empty() || desc2.empty()) return out;
  if (desc1.type() != CV_32F || desc2.type() != CV_32F || desc1.cols != desc2.cols)
    throw common::InvalidInput(
        "matchDescriptors: descriptors must be CV_32F with equal columns, got " +
        cv::typeToString(desc1.type()) + " x" + std::to_string(desc1.cols) + " and " +
        cv::typeToString(desc2.type()) + " x" + std::to_string(desc2.cols));
  cv::BFMatcher matcher(cv::NORM_L2, false);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(desc1, desc2, knn, 2, mask);
  const bool use_ratio = ratio > 0.0f && ratio < 1.0f;
  for (const auto& candidates : knn) {
    if (candidates.empty()) continue;
    const cv::DMatch& best = candidates[0];
    if (!(best.distance <= max_distance)) continue;
    if (use_ratio && candidates.size() > 1 && !(best.distance < ratio * candidates[1].distance))
      continue;
    out.push_back(best);
  }
  std::sort(out.begin(), out.end(),
            [](const cv::DMatch& a, const cv::DMatch& b) { return a.queryIdx < b.queryIdx; });
  return out;
}

}  // namespace

std::vector<cv::DMatch> matchDescriptors(const cv::Mat& desc1, const cv::Mat& desc2,
                                         float max_distance, float ratio) {
  return matchImpl(desc1, desc2, max_distance, ratio, cv::Mat());
}

std::vector<cv::DMatch> matchDescriptorsSameClass(const cv::Mat& desc1,
                                                  const std::vector<cv::KeyPoint>& keypoints1,
                                                  const cv::Mat& desc2,
                                                  const std::vector<cv::KeyPoint>& keypoints2,
                                                  float max_distance, float ratio) {
  if (static_cast<size_t>(desc1.rows) != keypoints1.size() ||
      static_cast<size_t>(desc2.rows) != keypoints2.size())
    throw common::InvalidInput("matchDescriptorsSameClass: " + std::to_string(keypoints1.size()) +
                               " / " + std::to_string(keypoints2.size()) + " keypoints for " +
                               std::to_string(desc1.rows) + " / " + std::to_string(desc2.rows) +
                               " descriptor rows");
  if (desc1.empty() || desc2.empty()) return {};
  cv::Mat mask(desc1.rows, desc2.rows, CV_8U);
  for (int i = 0; i < desc1.rows; ++i) {
    uint8_t* m = mask.ptr<uint8_t>(i);
    const int c = keypoints1[i].class_id;
    for (int j = 0; j < desc2.rows; ++j) m[j] = keypoints2[j].class_id == c ? 1 : 0;
  }
  return matchImpl(desc1, desc2, max_distance, ratio, mask);
}

PrecisionResult matchingPrecision(const std::vector<cv::KeyPoint>& keypoints1,
                                  const std::vector<cv::KeyPoint>& keypoints2,
                                  const std::vector<cv::DMatch>& matches, const cv::Matx33d& H,
                                  double tol_px) {
  PrecisionResult result;
  for (const cv::DMatch& m : matches) {
    if (m.queryIdx < 0 || m.queryIdx >= static_cast<int>(keypoints1.size()) || m.trainIdx < 0 ||
        m.trainIdx >= static_cast<int>(keypoints2.size()))
      throw common::InvalidInput("matchingPrecision: match (" + std::to_string(m.queryIdx) + ", " +
                                 std::to_string(m.trainIdx) + ") out of range of " +
                                 std::to_string(keypoints1.size()) + " and " +
                                 std::to_string(keypoints2.size()) + " keypoints");
    ++result.matches;
    cv::Point2d q;
    if (!project(H, keypoints1[m.queryIdx].pt, q)) continue;
    const cv::Point2f& p = keypoints2[m.trainIdx].pt;
    if (std::hypot(q.x - p.x, q.y - p.y) <= tol_px) ++result.correct;
  }
  if (result.matches > 0) result.precision = static_cast<double>(result.correct) / result.matches;
  return result;
}

cv::Matx33d loadHomography(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw common::FileFormatError("loadHomography: cannot open '" + path + "'");
  std::stringstream buffer;
  buffer << file.rdbuf();
  const std::string text = buffer.str();
  size_t first = 0;
  while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
  if (first == text.size())
    throw common::FileFormatError("loadHomography: '" + path + "' is empty");

  cv::Mat m;
  const char c = text[first];
  if (c == '<' || c == '%' || c == '{') {
    try {
      cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
      if (fs.isOpened()) {
        for (cv::FileNodeIterator it = fs.root().begin(); it != fs.root().end(); ++it) {
          cv::FileNode node = *it;
          if (!node.isMap()) continue;
          node >> m;
          if (!m.empty()) break;
        }
      }
    } catch (const cv::Exception& e) {
      throw common::FileFormatError("loadHomography: '" + path +
                                    "' is not a valid OpenCV storage: " + e.what());
    }
    if (m.empty())
      throw common::FileFormatError("loadHomography: '" + path + "' contains no matrix node");
    if (m.rows != 3 || m.cols != 3 || m.channels() != 1)
      throw common::FileFormatError("loadHomography: '" + path + "' holds a " +
                                    std::to_string(m.rows) + "x" + std::to_string(m.cols) +
                                    " matrix, expected 3x3");
    m.convertTo(m, CV_64F);
  } else {
    std::istringstream in(text);
    std::vector<double> values;
    std::string token;
    while (in >> token) {
      size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != token.size())
        throw common::FileFormatError("loadHomography: '" + path + "': '" + token +
                                      "' is not a number");
      values.push_back(v);
    }
    if (values.size() != 9)
      throw common::FileFormatError("loadHomography: '" + path + "' has " +
                                    std::to_string(values.size()) + " numbers, expected 9 (3x3)");
    m = cv::Mat(3, 3, CV_64F, values.data()).clone();
  }
  cv::Matx33d H;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) H(r, k) = m.at<double>(r, k);
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(H.val[i]))
      throw common::FileFormatError("loadHomography: '" + path + "' contains a non-finite value");
  return H;
}

}  // namespace ir_terrain::offline::evaluation
