#include "ir_terrain/segmentation/membership_segmenter.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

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
                const cv::Size& size) {
  if (size.width < 1 || size.height < 1)
    throw common::InvalidInput("segmentation: empty image size");
  if (!positions.empty() &&
      (memberships.type() != CV_32F || memberships.cols != common::kNumClasses ||
       memberships.rows != static_cast<int>(positions.size()))) {
    throw common::InvalidInput("segmentation: memberships must be CV_32F, one row of " +
                               std::to_string(common::kNumClasses) + " per feature (" +
                               std::to_string(positions.size()) + " features, got " +
                               std::to_string(memberships.rows) + "x" +
                               std::to_string(memberships.cols) + ")");
  }
}

// Winner-takes-all above the threshold, from a CV_32FC3 map of memberships of the output size.
void decide(const cv::Mat& maps, double threshold, Segmentation& out) {
  const cv::Size size = maps.size();
  out.labels.create(size, CV_8UC1);
  out.confidence.create(size, CV_32FC1);
  const float t = static_cast<float>(threshold);
  for (int r = 0; r < size.height; ++r) {
    const float* m = maps.ptr<float>(r);
    std::uint8_t* label = out.labels.ptr<std::uint8_t>(r);
    float* conf = out.confidence.ptr<float>(r);
    for (int c = 0; c < size.width; ++c, m += 3) {
      // Branch-free: class boundaries are everywhere in a terrain image.
      const float first_two = std::max(m[0], m[1]);
      const float best = std::max(first_two, m[2]);
      const int cls = m[2] > first_two ? 3 : (m[1] > m[0] ? 2 : 1);
      const bool known = best > t && best > 0;
      label[c] = static_cast<std::uint8_t>(known * cls);
      conf[c] = known ? best : 0.0f;
    }
  }
}

}  // namespace

void MembershipSegmenter::segment(const std::vector<cv::Point2f>& positions,
                                  const cv::Mat& memberships, const cv::Size& image_size,
                                  Segmentation& out) {
  static_assert(common::kNumClasses == 3, "one 4-lane vector holds the three sums and the count");
  checkInput(positions, memberships, image_size);
  const int g = params_.grid_factor;
  const cv::Size coarse((image_size.width + g - 1) / g, (image_size.height + g - 1) / g);
  // Per coarse cell: (sum of m_grass w, sum of m_trees w, sum of m_road w, count).
  accum_.create(coarse, CV_32FC4);
  accum_.setTo(cv::Scalar::all(0));

  const double r = params_.radius_px, r2 = r * r;
  const double inv_two_sigma2 = 1.0 / (2 * params_.sigma_px * params_.sigma_px);
  const double offset = 0.5 * (g - 1);  // pixel coordinate of coarse sample 0
  for (size_t f = 0; f < positions.size(); ++f) {
    const double fx = positions[f].x, fy = positions[f].y;
    const int j0 = std::max(0, static_cast<int>(std::ceil((fx - r - offset) / g)));
    const int j1 = std::min(coarse.width - 1, static_cast<int>(std::floor((fx + r - offset) / g)));
    const int i0 = std::max(0, static_cast<int>(std::ceil((fy - r - offset) / g)));
    const int i1 = std::min(coarse.height - 1, static_cast<int>(std::floor((fy + r - offset) / g)));
    if (j0 > j1 || i0 > i1) continue;
    // The Gaussian is separable: one weight per column and per row of the feature's window.
    wx_.resize(j1 - j0 + 1);
    for (int j = j0; j <= j1; ++j) {
      const double d = j * g + offset - fx;
      wx_[j - j0] = static_cast<float>(std::exp(-d * d * inv_two_sigma2));
    }
    const float* m = memberships.ptr<float>(static_cast<int>(f));
    const cv::v_float32x4 contribution(m[0], m[1], m[2], 0.0f);
    const cv::v_float32x4 one_more(0.0f, 0.0f, 0.0f, 1.0f);  // the count is not weighted
    for (int i = i0; i <= i1; ++i) {
      const double dy = i * g + offset - fy;
      const double rest = r2 - dy * dy;
      if (rest <= 0) continue;
      // Columns strictly inside the disc on this row: |j g + offset - fx| < sqrt(rest).
      const double half = std::sqrt(rest);
      const int a = std::max(j0, static_cast<int>(std::floor((fx - half - offset) / g)) + 1);
      const int b = std::min(j1, static_cast<int>(std::ceil((fx + half - offset) / g)) - 1);
      const cv::v_float32x4 row =
          contribution * cv::v_setall_f32(static_cast<float>(std::exp(-dy * dy * inv_two_sigma2)));
      float* cell = accum_.ptr<float>(i) + 4 * a;
      for (int j = a; j <= b; ++j, cell += 4) {
        cv::v_store(cell,
                    cv::v_fma(row, cv::v_setall_f32(wx_[j - j0]), cv::v_load(cell)) + one_more);
      }
    }
  }

  // Means per coarse cell, then bilinear resampling to the image (OpenCV's resize puts coarse
  // sample j at pixel j g + (g - 1) / 2, as the splatting above assumes).
  coarse_.create(coarse, CV_32FC3);
  for (int i = 0; i < coarse.height; ++i) {
    const float* a = accum_.ptr<float>(i);
    float* c = coarse_.ptr<float>(i);
    for (int j = 0; j < coarse.width; ++j, a += 4, c += 3) {
      const float inv = a[3] > 0 ? 1.0f / a[3] : 0.0f;
      c[0] = a[0] * inv;
      c[1] = a[1] * inv;
      c[2] = a[2] * inv;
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
  checkInput(positions, memberships, image_size);
  cv::Mat maps = cv::Mat::zeros(image_size, CV_32FC3);
  const double r2 = params.radius_px * params.radius_px;
  const double inv_two_sigma2 = 1.0 / (2 * params.sigma_px * params.sigma_px);
  for (int y = 0; y < image_size.height; ++y) {
    for (int x = 0; x < image_size.width; ++x) {
      double sum[common::kNumClasses] = {0, 0, 0};
      int n = 0;
      for (size_t f = 0; f < positions.size(); ++f) {
        const double dx = x - positions[f].x, dy = y - positions[f].y;
        const double d2 = dx * dx + dy * dy;
        if (d2 >= r2) continue;
        const double w = std::exp(-d2 * inv_two_sigma2);
        const float* m = memberships.ptr<float>(static_cast<int>(f));
        for (int c = 0; c < common::kNumClasses; ++c) sum[c] += m[c] * w;
        ++n;
      }
      for (int c = 0; c < common::kNumClasses; ++c) {
        maps.at<cv::Vec3f>(y, x)[c] = n ? static_cast<float>(sum[c] / n) : 0.0f;
      }
    }
  }
  decide(maps, params.threshold, out);
}

}  // namespace ir_terrain::segmentation
