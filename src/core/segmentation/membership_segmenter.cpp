#include "ir_terrain/segmentation/membership_segmenter.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain {

void SegmentationParams::validate() const {
  auto fail = [](const char* field, double value, const char* rule) {
    throw InvalidParameter(std::string("SegmentationParams.") + field + " = " +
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
                const cv::Size& size) {
  if (size.width < 1 || size.height < 1) throw InvalidInput("segmentation: empty image size");
  if (!positions.empty() && (memberships.type() != CV_32F || memberships.cols != kNumClasses ||
                             memberships.rows != static_cast<int>(positions.size()))) {
    throw InvalidInput(
        "segmentation: memberships must be CV_32F, one row of " + std::to_string(kNumClasses) +
        " per feature (" + std::to_string(positions.size()) + " features, got " +
        std::to_string(memberships.rows) + "x" + std::to_string(memberships.cols) + ")");
  }
}

// Winner-takes-all above the threshold, from per-class membership maps of the output size.
void decide(const cv::Mat (&maps)[kNumClasses], double threshold, Segmentation& out) {
  const cv::Size size = maps[0].size();
  out.labels.create(size, CV_8UC1);
  out.confidence.create(size, CV_32FC1);
  const float t = static_cast<float>(threshold);
  for (int r = 0; r < size.height; ++r) {
    const float* m0 = maps[0].ptr<float>(r);
    const float* m1 = maps[1].ptr<float>(r);
    const float* m2 = maps[2].ptr<float>(r);
    std::uint8_t* label = out.labels.ptr<std::uint8_t>(r);
    float* conf = out.confidence.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      float best = m0[c];
      std::uint8_t cls = 1;
      if (m1[c] > best) best = m1[c], cls = 2;
      if (m2[c] > best) best = m2[c], cls = 3;
      const bool known = best > t && best > 0;
      label[c] = known ? cls : 0;
      conf[c] = known ? best : 0.0f;
    }
  }
}

}  // namespace

void MembershipSegmenter::segment(const std::vector<cv::Point2f>& positions,
                                  const cv::Mat& memberships, const cv::Size& image_size,
                                  Segmentation& out) {
  static_assert(kNumClasses == 3, "decide() unrolls three classes");
  checkInput(positions, memberships, image_size);
  const int g = params_.grid_factor;
  const cv::Size coarse((image_size.width + g - 1) / g, (image_size.height + g - 1) / g);
  for (auto& s : sums_) {
    s.create(coarse, CV_32FC1);
    s.setTo(0);
  }
  count_.create(coarse, CV_32FC1);
  count_.setTo(0);

  const double r = params_.radius_px, r2 = r * r;
  const double inv_two_sigma2 = 1.0 / (2 * params_.sigma_px * params_.sigma_px);
  const double offset = 0.5 * (g - 1);  // pixel coordinate of coarse sample 0
  std::vector<float>& wx = wx_;
  std::vector<float>& wy = wy_;
  std::vector<double>& dx2 = dx2_;
  std::vector<double>& dy2 = dy2_;
  for (size_t f = 0; f < positions.size(); ++f) {
    const double fx = positions[f].x, fy = positions[f].y;
    const int j0 = std::max(0, static_cast<int>(std::ceil((fx - r - offset) / g)));
    const int j1 = std::min(coarse.width - 1, static_cast<int>(std::floor((fx + r - offset) / g)));
    const int i0 = std::max(0, static_cast<int>(std::ceil((fy - r - offset) / g)));
    const int i1 = std::min(coarse.height - 1, static_cast<int>(std::floor((fy + r - offset) / g)));
    if (j0 > j1 || i0 > i1) continue;
    // The Gaussian is separable: one weight per column and per row of the feature's window.
    wx.resize(j1 - j0 + 1);
    dx2.resize(wx.size());
    for (int j = j0; j <= j1; ++j) {
      const double d = j * g + offset - fx;
      dx2[j - j0] = d * d;
      wx[j - j0] = static_cast<float>(std::exp(-d * d * inv_two_sigma2));
    }
    wy.resize(i1 - i0 + 1);
    dy2.resize(wy.size());
    for (int i = i0; i <= i1; ++i) {
      const double d = i * g + offset - fy;
      dy2[i - i0] = d * d;
      wy[i - i0] = static_cast<float>(std::exp(-d * d * inv_two_sigma2));
    }
    const float* m = memberships.ptr<float>(static_cast<int>(f));
    for (int i = i0; i <= i1; ++i) {
      const double rest = r2 - dy2[i - i0];
      if (rest <= 0) continue;
      // Columns inside the disc on this row: |j g + offset - fx| < sqrt(rest).
      const double half = std::sqrt(rest);
      const int a = std::max(j0, static_cast<int>(std::floor((fx - half - offset) / g)) + 1);
      const int b = std::min(j1, static_cast<int>(std::ceil((fx + half - offset) / g)) - 1);
      float* s0 = sums_[0].ptr<float>(i);
      float* s1 = sums_[1].ptr<float>(i);
      float* s2 = sums_[2].ptr<float>(i);
      float* n = count_.ptr<float>(i);
      const float row_w = wy[i - i0];
      for (int j = a; j <= b; ++j) {
        if (dx2[j - j0] + dy2[i - i0] >= r2) continue;  // rounding at the disc's edge
        const float w = row_w * wx[j - j0];
        s0[j] += m[0] * w;
        s1[j] += m[1] * w;
        s2[j] += m[2] * w;
        n[j] += 1.0f;
      }
    }
  }

  const cv::Size padded(coarse.width * g, coarse.height * g);
  for (int c = 0; c < kNumClasses; ++c) {
    coarse_[c].create(coarse, CV_32FC1);
    cv::divide(sums_[c], cv::max(count_, 1.0f), coarse_[c]);
    if (g == 1) {
      fine_[c] = coarse_[c];
    } else {
      cv::resize(coarse_[c], fine_[c], padded, 0, 0, cv::INTER_LINEAR);
      fine_[c] = fine_[c](cv::Rect(0, 0, image_size.width, image_size.height));
    }
  }
  decide(fine_, params_.threshold, out);
}

void MembershipSegmenter::segmentDirect(const std::vector<cv::Point2f>& positions,
                                        const cv::Mat& memberships, const cv::Size& image_size,
                                        const SegmentationParams& params, Segmentation& out) {
  params.validate();
  checkInput(positions, memberships, image_size);
  cv::Mat maps[kNumClasses];
  for (auto& m : maps) m = cv::Mat::zeros(image_size, CV_32FC1);
  const double r2 = params.radius_px * params.radius_px;
  const double inv_two_sigma2 = 1.0 / (2 * params.sigma_px * params.sigma_px);
  for (int y = 0; y < image_size.height; ++y) {
    for (int x = 0; x < image_size.width; ++x) {
      double sum[kNumClasses] = {0, 0, 0};
      int n = 0;
      for (size_t f = 0; f < positions.size(); ++f) {
        const double dx = x - positions[f].x, dy = y - positions[f].y;
        const double d2 = dx * dx + dy * dy;
        if (d2 >= r2) continue;
        const double w = std::exp(-d2 * inv_two_sigma2);
        const float* m = memberships.ptr<float>(static_cast<int>(f));
        for (int c = 0; c < kNumClasses; ++c) sum[c] += m[c] * w;
        ++n;
      }
      for (int c = 0; c < kNumClasses; ++c) {
        maps[c].at<float>(y, x) = n ? static_cast<float>(sum[c] / n) : 0.0f;
      }
    }
  }
  decide(maps, params.threshold, out);
}

}  // namespace ir_terrain
