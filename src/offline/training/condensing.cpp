#include "ir_terrain/offline/training/condensing.h"

#include <algorithm>
#include <limits>
#include <random>
#include <string>

#include <opencv2/core/hal/hal.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/learning/pruned_prototype_search.h"

namespace ir_terrain::offline::training {

namespace {

// Features visited between two rebuilds of the prototype indexes; the prototypes added in
// between are compared one by one, so that the result is the sequential rule's.
constexpr int kChunk = 1024;

constexpr float kFar = std::numeric_limits<float>::infinity();

// The prototypes of one class and an exact index over them.
struct ClassPrototypes {
  std::vector<int> rows;
  learning::PrunedPrototypeSearch index;
  int indexed = 0;  ///< rows.size() when the index was built

  void rebuild(const cv::Mat& descriptors) {
    indexed = static_cast<int>(rows.size());
    if (rows.empty()) return;
    cv::Mat prototypes(indexed, descriptors.cols, CV_32F);
    for (int i = 0; i < indexed; ++i) descriptors.row(rows[i]).copyTo(prototypes.row(i));
    index.build(prototypes);
  }
};

void checkInput(const cv::Mat& descriptors, const std::vector<int>& labels, int class_count) {
  common::requireClassCount("condensePrototypes", class_count);
  if (descriptors.type() != CV_32F || descriptors.rows == 0) {
    throw common::InvalidInput("condensePrototypes: descriptors must be a non-empty CV_32F matrix");
  }
  if (static_cast<int>(labels.size()) != descriptors.rows) {
    throw common::InvalidInput("condensePrototypes: " + std::to_string(labels.size()) +
                               " labels for " + std::to_string(descriptors.rows) + " descriptors");
  }
  for (int l : labels) {
    if (l < 1 || l > class_count) {
      throw common::InvalidInput("condensePrototypes: label " + std::to_string(l) +
                                 " is not a terrain class (1-" + std::to_string(class_count) + ")");
    }
  }
}

// Fisher-Yates on mt19937's raw output: the same order on every platform (std::shuffle's is
// left to the library).
std::vector<int> shuffledRows(int n, std::uint32_t seed) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::mt19937 rng(seed);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng() % (i + 1)]);
  return order;
}

}  // namespace

void CondensingParams::validate() const {
  common::requireParameter(margin >= 0 && margin <= 10, "CondensingParams", "margin", margin,
                           "must be in [0, 10]");
}

std::vector<int> condensePrototypes(const cv::Mat& descriptors, const std::vector<int>& labels,
                                    int class_count, const CondensingParams& params,
                                    CondensingReport* report) {
  params.validate();
  checkInput(descriptors, labels, class_count);
  const int n = descriptors.rows;
  const float factor = static_cast<float>((1 + params.margin) * (1 + params.margin));
  const std::vector<int> order = shuffledRows(n, params.seed);

  std::vector<ClassPrototypes> store(class_count);
  std::vector<bool> is_prototype(n, false);
  auto addPrototype = [&](int row) {
    is_prototype[row] = true;
    store[labels[row] - 1].rows.push_back(row);
  };
  addPrototype(order[0]);

  int passes = 0;
  for (bool added = true; added;) {
    added = false;
    ++passes;
    std::vector<int> visit;
    for (int row : order) {
      if (!is_prototype[row]) visit.push_back(row);
    }
    for (size_t first = 0; first < visit.size(); first += kChunk) {
      const int count = static_cast<int>(std::min<size_t>(kChunk, visit.size() - first));
      cv::Mat queries(count, descriptors.cols, CV_32F);
      for (int i = 0; i < count; ++i) descriptors.row(visit[first + i]).copyTo(queries.row(i));
      // Squared distance of every query to the nearest prototype of each class, as of now.
      std::vector<float> nearest(static_cast<size_t>(count) * class_count);
      for (int c = 0; c < class_count; ++c) {
        store[c].rebuild(descriptors);
        if (store[c].indexed == 0) {
          for (int i = 0; i < count; ++i) nearest[i * class_count + c] = kFar;
          continue;
        }
        cv::Mat indices, distances;
        store[c].index.knn(queries, 1, indices, distances);
        for (int i = 0; i < count; ++i) {
          const float d = distances.at<float>(i, 0);
          nearest[i * class_count + c] = d * d;
        }
      }
      for (int i = 0; i < count; ++i) {
        const int row = visit[first + i];
        const float* q = descriptors.ptr<float>(row);
        float* d = &nearest[static_cast<size_t>(i) * class_count];
        for (int c = 0; c < class_count; ++c) {  // prototypes added since the rebuild
          const std::vector<int>& rows = store[c].rows;
          for (size_t j = store[c].indexed; j < rows.size(); ++j) {
            d[c] = std::min(
                d[c], cv::hal::normL2Sqr_(q, descriptors.ptr<float>(rows[j]), descriptors.cols));
          }
        }
        const int own = labels[row] - 1;
        float other = kFar;
        for (int c = 0; c < class_count; ++c) {
          if (c != own) other = std::min(other, d[c]);
        }
        if (!(factor * d[own] < other)) {
          addPrototype(row);
          added = true;
        }
      }
    }
  }

  std::vector<int> prototypes;
  for (int row = 0; row < n; ++row) {
    if (is_prototype[row]) prototypes.push_back(row);
  }
  if (report) {
    report->before.assign(class_count, 0);
    report->after.assign(class_count, 0);
    for (int row = 0; row < n; ++row) {
      ++report->before[labels[row] - 1];
      if (is_prototype[row]) ++report->after[labels[row] - 1];
    }
    report->passes = passes;
  }
  return prototypes;
}

}  // namespace ir_terrain::offline::training
