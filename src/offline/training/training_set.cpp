#include "ir_terrain/offline/training/training_set.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/features/surf_scale.h"
#include "ir_terrain/learning/descriptor_index.h"

namespace ir_terrain::offline::training {

std::vector<int> TrainingSet::countPerClass() const {
  std::vector<int> counts(classes.size(), 0);
  for (int l : labels) {
    if (l >= 1 && l <= classes.size()) ++counts[l - 1];
  }
  return counts;
}

TrainingSet TrainingSet::subset(const std::vector<bool>& keep) const {
  CV_Assert(static_cast<int>(keep.size()) == size());
  TrainingSet out;
  out.classes = classes;
  out.frame_names = frame_names;
  const int n = static_cast<int>(std::count(keep.begin(), keep.end(), true));
  out.descriptors.create(n, descriptors.cols, CV_32F);
  int row = 0;
  for (int i = 0; i < size(); ++i) {
    if (!keep[i]) continue;
    descriptors.row(i).copyTo(out.descriptors.row(row++));
    out.labels.push_back(labels[i]);
    if (!keypoints.empty()) out.keypoints.push_back(keypoints[i]);
    if (!frame.empty()) out.frame.push_back(frame[i]);
  }
  return out;
}

void ExtractionParams::validate() const {
  features.validate();
  common::requireRange("ExtractionParams", "min_label_purity", min_label_purity, 0, 1);
  common::requireParameter(support_radius_scale > 0 && support_radius_scale <= 20,
                           "ExtractionParams", "support_radius_scale", support_radius_scale,
                           "must be in (0, 20]");
}

void EditingParams::validate() const {
  common::requireRange("EditingParams", "k", k, 1, 50);
  common::requireParameter(min_agreeing >= 0 && min_agreeing <= k, "EditingParams", "min_agreeing",
                           min_agreeing, "must be in [0, k]");
}

namespace {

// Share of `label` in a square window of half-size r around (x, y), from per-class integral
// images of the label map (a square approximates the disc well enough for a purity check).
double labelPurity(const std::vector<cv::Mat>& integrals, int label, double x, double y, double r) {
  const cv::Mat& any = integrals[0];
  const int x0 = std::clamp(static_cast<int>(std::floor(x - r)), 0, any.cols - 1);
  const int x1 = std::clamp(static_cast<int>(std::ceil(x + r)) + 1, 1, any.cols - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(y - r)), 0, any.rows - 1);
  const int y1 = std::clamp(static_cast<int>(std::ceil(y + r)) + 1, 1, any.rows - 1);
  auto box = [&](const cv::Mat& s) {
    return s.at<int>(y1, x1) - s.at<int>(y0, x1) - s.at<int>(y1, x0) + s.at<int>(y0, x0);
  };
  const int total = box(any);
  return total > 0 ? static_cast<double>(box(integrals[label])) / total : 0.0;
}

}  // namespace

void extractLabelledFeatures(features::USurf& usurf, const cv::Mat& image, const cv::Mat& labels,
                             const ExtractionParams& params, int frame, TrainingSet& out) {
  if (labels.size() != image.size() || labels.type() != CV_8UC1) {
    throw common::InvalidInput("labels must be CV_8UC1 of the image's size");
  }
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  usurf.detectAndDescribe(image, keypoints, descriptors);
  const int class_count = out.classes.size();
  std::vector<cv::Mat> integrals(class_count + 1);
  if (params.min_label_purity > 0) {
    cv::integral(cv::Mat(labels.size(), CV_8UC1, cv::Scalar(1)), integrals[0], CV_32S);
    for (int c = 1; c <= class_count; ++c) {
      cv::Mat mask = labels == c;
      cv::integral(mask / 255, integrals[c], CV_32S);
    }
  }
  if (out.descriptors.empty()) out.descriptors.create(0, descriptors.cols, CV_32F);
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const cv::KeyPoint& kp = keypoints[i];
    const int x = std::clamp(static_cast<int>(std::lround(kp.pt.x)), 0, labels.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(kp.pt.y)), 0, labels.rows - 1);
    const int label = labels.at<std::uint8_t>(y, x);
    if (label < 1 || label > class_count) continue;
    if (params.min_label_purity > 0) {
      const double scale = features::surfScaleOfFilterSize<double>(kp.size);
      if (labelPurity(integrals, label, kp.pt.x, kp.pt.y, params.support_radius_scale * scale) <
          params.min_label_purity) {
        continue;
      }
    }
    out.descriptors.push_back(descriptors.row(static_cast<int>(i)));
    out.labels.push_back(label);
    out.keypoints.push_back(kp);
    out.frame.push_back(frame);
  }
}

TrainingSet extractTrainingSet(const offline::dataset::Dataset& dataset,
                               const std::vector<std::string>& frames,
                               const ExtractionParams& params, const ProgressCallback& progress) {
  params.validate();
  features::USurf usurf(params.features);
  TrainingSet set;
  set.classes = dataset.classes();
  set.frame_names = frames;
  for (size_t f = 0; f < frames.size(); ++f) {
    const cv::Mat image = dataset.image(frames[f]);
    const cv::Mat labels = dataset.labels(frames[f]);
    extractLabelledFeatures(usurf, image, labels, params, static_cast<int>(f), set);
    if (progress) progress(static_cast<int>(f) + 1, static_cast<int>(frames.size()));
  }
  return set;
}

TrainingSet sampleTrainingSet(const TrainingSet& set, int max_features, std::uint32_t seed) {
  if (max_features < 1) {
    throw common::InvalidParameter(
        "sampleTrainingSet: max_features = " + std::to_string(max_features) + ": must be >= 1");
  }
  if (set.size() <= max_features) return set;
  const std::vector<int> counts = set.countPerClass();
  std::vector<std::vector<int>> rows(counts.size());
  for (int i = 0; i < set.size(); ++i) rows[set.labels[i] - 1].push_back(i);
  std::mt19937 rng(seed);
  std::vector<bool> keep(set.size(), false);
  for (size_t c = 0; c < rows.size(); ++c) {
    if (rows[c].empty()) continue;
    const int take = std::max<int>(
        1, static_cast<int>(static_cast<double>(max_features) * rows[c].size() / set.size()));
    // A partial Fisher-Yates on mt19937's raw output: the same sample on every platform.
    for (int i = 0; i < take; ++i) {
      const int j = i + static_cast<int>(rng() % (rows[c].size() - i));
      std::swap(rows[c][i], rows[c][j]);
      keep[rows[c][i]] = true;
    }
  }
  return set.subset(keep);
}

TrainingSet editTrainingSet(const TrainingSet& set, const EditingParams& params,
                            EditingReport* report, const ProgressCallback& progress) {
  params.validate();
  if (set.size() == 0) throw common::InvalidInput("editTrainingSet: the training set is empty");
  learning::DescriptorIndex index;
  index.build(set.descriptors);
  const std::vector<int> same =
      learning::countSameClassNeighbours(index, set.descriptors, set.labels, params.k, progress);
  std::vector<bool> keep(set.size());
  for (int i = 0; i < set.size(); ++i) keep[i] = same[i] >= params.min_agreeing;
  TrainingSet edited = set.subset(keep);
  if (report) {
    report->before = set.countPerClass();
    report->after = edited.countPerClass();
  }
  return edited;
}

}  // namespace ir_terrain::offline::training
