#include "ir_terrain/segmentation/membership_segmenter.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::segmentation {

void SegmentationParams::validate() const {
  auto fail = [](const char* field, double value, const char* rule) {
    throw common::InvalidParameter(std::string("SegmentationParams.") + field + " = " +
                                   std::to_string(value) + ": " + rule);
  };
  if (!(radius_px > 0 && radius_px <= 1000)) fail("radius_px", radius_px, "must be in (0, 1000]");
  if (!(sigma_px > 0 && sigma_px <= 1000)) fail("sigma_px", sigma_px, "must be in (0, 1000]");
  if (!(threshold >= 0 && threshold <= 1)) fail("threshold", threshold, "must be in [0, 1]");
  if (grid_factor < 1 || grid_factor > 64) fail("grid_factor", grid_factor, "must be in [1, 64]");
}

MembershipSegmenter::MembershipSegmenter(const SegmentationParams& params) {
  setParams(params);
}

void MembershipSegmenter::setParams(const SegmentationParams& params) {
  params.validate();
  params_ = params;
}

namespace {

void checkInput(const std::vector<cv::Point2f>& positions, const cv::Mat& memberships,
                int class_count, const cv::Size& size) {
  if (size.width < 1 || size.height < 1)
    throw common::InvalidInput("segmentation: empty image size");
  if (!positions.empty() &&
      (memberships.type() != CV_32F || memberships.rows != static_cast<int>(positions.size()))) {
    throw common::InvalidInput("segmentation: memberships must be CV_32F, one row per feature (" +
                               std::to_string(positions.size()) + " features, got " +
                               std::to_string(memberships.rows) + "x" +
                               std::to_string(memberships.cols) + " of type " +
                               cv::typeToString(memberships.type()) + ")");
  }
  common::requireClassCount("segmentation: memberships", class_count);
}

// The label of one pixel's memberships m[0..N): the first largest class, 0 below the threshold.
// N known at compile time for the common counts: the loop unrolls to branch-free selects, which
// matter, as class boundaries are everywhere in a terrain image.
template <int N>
inline void decidePixel(const float* m, float t, std::uint8_t& label, float& conf) {
  float best = m[0];
  int cls = 1;
  for (int k = 1; k < N; ++k) {
    const bool better = m[k] > best;
    cls = better ? k + 1 : cls;
    best = better ? m[k] : best;
  }
  const bool known = best > t && best > 0;
  label = static_cast<std::uint8_t>(known * cls);
  conf = known ? best : 0.0f;
}

template <int N>
void decideRows(const cv::Mat& maps, float t, Segmentation& out) {
  for (int r = 0; r < maps.rows; ++r) {
    const float* m = maps.ptr<float>(r);
    std::uint8_t* label = out.labels.ptr<std::uint8_t>(r);
    float* conf = out.confidence.ptr<float>(r);
    for (int c = 0; c < maps.cols; ++c, m += N) decidePixel<N>(m, t, label[c], conf[c]);
  }
}

void decideRowsAnyCount(const cv::Mat& maps, float t, Segmentation& out) {
  const int n = maps.channels();
  for (int r = 0; r < maps.rows; ++r) {
    const float* m = maps.ptr<float>(r);
    std::uint8_t* label = out.labels.ptr<std::uint8_t>(r);
    float* conf = out.confidence.ptr<float>(r);
    for (int c = 0; c < maps.cols; ++c, m += n) {
      float best = m[0];
      int cls = 1;
      for (int k = 1; k < n; ++k) {
        if (m[k] > best) {
          best = m[k];
          cls = k + 1;
        }
      }
      const bool known = best > t && best > 0;
      label[c] = static_cast<std::uint8_t>(known * cls);
      conf[c] = known ? best : 0.0f;
    }
  }
}

// Winner-takes-all above the threshold, from a CV_32FC(N) map of memberships of the output size.
void decide(const cv::Mat& maps, double threshold, Segmentation& out) {
  out.labels.create(maps.size(), CV_8UC1);
  out.confidence.create(maps.size(), CV_32FC1);
  const float t = static_cast<float>(threshold);
  switch (maps.channels()) {
    case 2:
      return decideRows<2>(maps, t, out);
    case 3:
      return decideRows<3>(maps, t, out);
    case 4:
      return decideRows<4>(maps, t, out);
    default:
      return decideRowsAnyCount(maps, t, out);
  }
}

}  // namespace

namespace {

// Splats every feature onto `accum` (coarse.height x coarse.width cells of 4 V floats: the N
// weighted membership sums, then the count at lane N, then zeros). V vectors of four lanes per
// cell; V = 1 for up to three classes.
template <int V>
void splatFeatures(const std::vector<cv::Point2f>& positions, const cv::Mat& memberships,
                   const SegmentationParams& params, cv::Mat& accum, std::vector<float>& wx) {
  const int n = memberships.cols;
  const int g = params.grid_factor;
  const cv::Size coarse(accum.cols / (4 * V), accum.rows);
  const double r = params.radius_px, r2 = r * r;
  const double inv_two_sigma2 = 1.0 / (2 * params.sigma_px * params.sigma_px);
  const double offset = 0.5 * (g - 1);  // pixel coordinate of coarse sample 0
  float count_lanes[4 * V] = {};
  count_lanes[n] = 1.0f;  // the count is not weighted
  cv::v_float32x4 one_more[V];
  for (int v = 0; v < V; ++v) one_more[v] = cv::v_load(count_lanes + 4 * v);
  for (size_t f = 0; f < positions.size(); ++f) {
    const double fx = positions[f].x, fy = positions[f].y;
    const int j0 = std::max(0, static_cast<int>(std::ceil((fx - r - offset) / g)));
    const int j1 = std::min(coarse.width - 1, static_cast<int>(std::floor((fx + r - offset) / g)));
    const int i0 = std::max(0, static_cast<int>(std::ceil((fy - r - offset) / g)));
    const int i1 = std::min(coarse.height - 1, static_cast<int>(std::floor((fy + r - offset) / g)));
    if (j0 > j1 || i0 > i1) continue;
    // The Gaussian is separable: one weight per column and per row of the feature's window.
    wx.resize(j1 - j0 + 1);
    for (int j = j0; j <= j1; ++j) {
      const double d = j * g + offset - fx;
      wx[j - j0] = static_cast<float>(std::exp(-d * d * inv_two_sigma2));
    }
    float lanes[4 * V] = {};
    const float* m = memberships.ptr<float>(static_cast<int>(f));
    std::copy(m, m + n, lanes);
    cv::v_float32x4 contribution[V];
    for (int v = 0; v < V; ++v) contribution[v] = cv::v_load(lanes + 4 * v);
    for (int i = i0; i <= i1; ++i) {
      const double dy = i * g + offset - fy;
      const double rest = r2 - dy * dy;
      if (rest <= 0) continue;
      // Columns strictly inside the disc on this row: |j g + offset - fx| < sqrt(rest).
      const double half = std::sqrt(rest);
      const int a = std::max(j0, static_cast<int>(std::floor((fx - half - offset) / g)) + 1);
      const int b = std::min(j1, static_cast<int>(std::ceil((fx + half - offset) / g)) - 1);
      const cv::v_float32x4 wy =
          cv::v_setall_f32(static_cast<float>(std::exp(-dy * dy * inv_two_sigma2)));
      cv::v_float32x4 row[V];
      for (int v = 0; v < V; ++v) row[v] = contribution[v] * wy;
      float* cell = accum.ptr<float>(i) + 4 * V * a;
      for (int j = a; j <= b; ++j) {
        const cv::v_float32x4 w = cv::v_setall_f32(wx[j - j0]);
        for (int v = 0; v < V; ++v, cell += 4) {
          cv::v_store(cell, cv::v_fma(row[v], w, cv::v_load(cell)) + one_more[v]);
        }
      }
    }
  }
}

}  // namespace

void MembershipSegmenter::segment(const std::vector<cv::Point2f>& positions,
                                  const cv::Mat& memberships, const cv::Size& image_size,
                                  Segmentation& out) {
  if (image_size.width < 1 || image_size.height < 1)
    throw common::InvalidInput("segmentation: empty image size");
  if (positions.empty()) {  // no feature within r of any pixel: all unknown
    out.labels = cv::Mat::zeros(image_size, CV_8UC1);
    out.confidence = cv::Mat::zeros(image_size, CV_32FC1);
    return;
  }
  const int n = memberships.cols;
  checkInput(positions, memberships, n, image_size);
  const int g = params_.grid_factor;
  const cv::Size coarse((image_size.width + g - 1) / g, (image_size.height + g - 1) / g);
  // Per coarse cell: the n sums of m_c w, the count, padding to whole 4-lane vectors.
  const int vectors = (n + 1 + 3) / 4;
  accum_.create(coarse.height, coarse.width * 4 * vectors, CV_32FC1);
  accum_.setTo(cv::Scalar::all(0));
  switch (vectors) {
    case 1:
      splatFeatures<1>(positions, memberships, params_, accum_, wx_);
      break;
    case 2:
      splatFeatures<2>(positions, memberships, params_, accum_, wx_);
      break;
    case 3:
      splatFeatures<3>(positions, memberships, params_, accum_, wx_);
      break;
    case 4:
      splatFeatures<4>(positions, memberships, params_, accum_, wx_);
      break;
    default:
      static_assert(common::ClassSet::kMaxClasses + 1 <= 4 * 5, "five vectors hold every count");
      splatFeatures<5>(positions, memberships, params_, accum_, wx_);
      break;
  }

  // Means per coarse cell, then bilinear resampling to the image (OpenCV's resize puts coarse
  // sample j at pixel j g + (g - 1) / 2, as the splatting above assumes).
  coarse_.create(coarse, CV_32FC(n));
  const int stride = 4 * vectors;
  for (int i = 0; i < coarse.height; ++i) {
    const float* a = accum_.ptr<float>(i);
    float* c = coarse_.ptr<float>(i);
    for (int j = 0; j < coarse.width; ++j, a += stride, c += n) {
      const float inv = a[n] > 0 ? 1.0f / a[n] : 0.0f;
      for (int k = 0; k < n; ++k) c[k] = a[k] * inv;
    }
  }
  if (g == 1) {
    fine_ = coarse_;
  } else {
    cv::resize(coarse_, fine_, cv::Size(coarse.width * g, coarse.height * g), 0, 0,
               cv::INTER_LINEAR);
    fine_ = fine_(cv::Rect(0, 0, image_size.width, image_size.height));
  }
  decide(fine_, params_.threshold, out);
}

void MembershipSegmenter::segmentDirect(const std::vector<cv::Point2f>& positions,
                                        const cv::Mat& memberships, const cv::Size& image_size,
                                        const SegmentationParams& params, Segmentation& out) {
  params.validate();
  if (image_size.width < 1 || image_size.height < 1)
    throw common::InvalidInput("segmentation: empty image size");
  if (positions.empty()) {
    out.labels = cv::Mat::zeros(image_size, CV_8UC1);
    out.confidence = cv::Mat::zeros(image_size, CV_32FC1);
    return;
  }
  const int n = memberships.cols;
  checkInput(positions, memberships, n, image_size);
  cv::Mat maps = cv::Mat::zeros(image_size, CV_32FC(n));
  std::vector<double> sum(n);
  const double r2 = params.radius_px * params.radius_px;
  const double inv_two_sigma2 = 1.0 / (2 * params.sigma_px * params.sigma_px);
  for (int y = 0; y < image_size.height; ++y) {
    for (int x = 0; x < image_size.width; ++x) {
      std::fill(sum.begin(), sum.end(), 0.0);
      int count = 0;
      for (size_t f = 0; f < positions.size(); ++f) {
        const double dx = x - positions[f].x, dy = y - positions[f].y;
        const double d2 = dx * dx + dy * dy;
        if (d2 >= r2) continue;
        const double w = std::exp(-d2 * inv_two_sigma2);
        const float* m = memberships.ptr<float>(static_cast<int>(f));
        for (int c = 0; c < n; ++c) sum[c] += m[c] * w;
        ++count;
      }
      float* out_m = maps.ptr<float>(y) + static_cast<size_t>(x) * n;
      for (int c = 0; c < n; ++c) out_m[c] = count ? static_cast<float>(sum[c] / count) : 0.0f;
    }
  }
  decide(maps, params.threshold, out);
}

}  // namespace ir_terrain::segmentation
