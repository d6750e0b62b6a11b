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

// Features decided per chunk: the index search runs for a chunk at a time, and what was added
// within it is compared one by one, so that the decisions are the sequential rule's.
constexpr int kChunk = 1024;
// A feature whose last check saw all but at most this many of today's prototypes (a later pass:
// every feature left out was absorbed when last checked) is compared with those alone: distances
// only shrink, so the nearest of each class is the older nearest or one of the new.
constexpr size_t kIncrementalLimit = 1024;
// An index is built again once the one-by-one comparisons with the prototypes added since its
// build have cost about what building it costs (its principal axes: some dims / 2 comparisons'
// work per prototype); so the rebuilds cost at most about as much as those comparisons.
constexpr double kRebuildComparisonsPerPrototype = 32;

constexpr float kFar = std::numeric_limits<float>::infinity();

// The prototypes of one class and an exact index over the first `indexed` of them.
struct ClassPrototypes {
  std::vector<int> rows;
  learning::PrunedPrototypeSearch index;
  int indexed = 0;
  double comparisons_since_build = 0;  ///< query x prototype, with rows[indexed..]

  int unindexed() const { return static_cast<int>(rows.size()) - indexed; }

  void rebuildWhenWorthIt(const cv::Mat& descriptors) {
    if (unindexed() == 0) return;
    if (indexed > 0 && comparisons_since_build < kRebuildComparisonsPerPrototype * indexed) return;
    indexed = static_cast<int>(rows.size());
    comparisons_since_build = 0;
    cv::Mat prototypes(indexed, descriptors.cols, CV_32F);
    for (int i = 0; i < indexed; ++i) descriptors.row(rows[i]).copyTo(prototypes.row(i));
    index.build(prototypes);
  }
};

float squaredDistance(const cv::Mat& descriptors, int a, int b) {
  return cv::hal::normL2Sqr_(descriptors.ptr<float>(a), descriptors.ptr<float>(b),
                             descriptors.cols);
}

// Absorbed: the nearest prototype of its own class is clearly nearer than any other class's.
bool absorbed(const float* nearest, int own, int class_count, float factor) {
  float other = kFar;
  for (int c = 0; c < class_count; ++c) {
    if (c != own) other = std::min(other, nearest[c]);
  }
  return factor * nearest[own] < other;
}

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
                                    CondensingReport* report, const CondensingProgress& progress) {
  params.validate();
  checkInput(descriptors, labels, class_count);
  const int n = descriptors.rows;
  const float factor = static_cast<float>((1 + params.margin) * (1 + params.margin));
  const std::vector<int> order = shuffledRows(n, params.seed);

  std::vector<ClassPrototypes> store(class_count);
  std::vector<int> added;  // every prototype, in the order added
  std::vector<bool> is_prototype(n, false);
  auto addPrototype = [&](int row) {
    is_prototype[row] = true;
    store[labels[row] - 1].rows.push_back(row);
    added.push_back(row);
  };
  addPrototype(order[0]);
  // Of each feature left out: the squared distance to the nearest prototype of each class when
  // it was last checked, and how many prototypes there were then (-1: never checked).
  std::vector<float> nearest(static_cast<size_t>(n) * class_count, kFar);
  std::vector<int> checked_at(n, -1);

  int passes = 0;
  for (bool grew = true; grew;) {
    grew = false;
    ++passes;
    std::vector<int> visit;
    for (int row : order) {
      if (!is_prototype[row]) visit.push_back(row);
    }
    for (size_t first = 0; first < visit.size(); first += kChunk) {
      const size_t end = std::min(visit.size(), first + kChunk);
      // Searched in the indexes: the features never checked, or checked before many of today's
      // prototypes.
      std::vector<int> searched;
      std::vector<bool> is_searched(end - first, false);
      for (size_t k = first; k < end; ++k) {
        const int row = visit[k];
        if (checked_at[row] < 0 || added.size() - checked_at[row] > kIncrementalLimit) {
          searched.push_back(row);
          is_searched[k - first] = true;
        }
      }
      if (!searched.empty()) {
        cv::Mat queries(static_cast<int>(searched.size()), descriptors.cols, CV_32F);
        for (size_t i = 0; i < searched.size(); ++i) {
          descriptors.row(searched[i]).copyTo(queries.row(static_cast<int>(i)));
        }
        for (int c = 0; c < class_count; ++c) {
          ClassPrototypes& prototypes = store[c];
          prototypes.rebuildWhenWorthIt(descriptors);
          cv::Mat indices, distances;
          if (prototypes.indexed > 0) prototypes.index.knn(queries, 1, indices, distances);
          for (size_t i = 0; i < searched.size(); ++i) {
            // The same distance as the one-by-one comparisons compute, of the nearest found.
            nearest[static_cast<size_t>(searched[i]) * class_count + c] =
                prototypes.indexed > 0
                    ? squaredDistance(descriptors, searched[i],
                                      prototypes.rows[indices.at<int>(static_cast<int>(i), 0)])
                    : kFar;
          }
        }
      }
      for (size_t k = first; k < end; ++k) {
        const int row = visit[k];
        float* d = &nearest[static_cast<size_t>(row) * class_count];
        if (is_searched[k - first]) {
          for (int c = 0; c < class_count; ++c) {  // prototypes added since the index's build
            const std::vector<int>& rows = store[c].rows;
            for (size_t j = store[c].indexed; j < rows.size(); ++j) {
              d[c] = std::min(d[c], squaredDistance(descriptors, row, rows[j]));
            }
          }
        } else {
          for (size_t j = checked_at[row]; j < added.size(); ++j) {
            float& to_class = d[labels[added[j]] - 1];
            to_class = std::min(to_class, squaredDistance(descriptors, row, added[j]));
          }
        }
        if (absorbed(d, labels[row] - 1, class_count, factor)) {
          checked_at[row] = static_cast<int>(added.size());
        } else {
          addPrototype(row);
          grew = true;
        }
      }
      for (ClassPrototypes& prototypes : store) {
        prototypes.comparisons_since_build +=
            static_cast<double>(searched.size()) * prototypes.unindexed();
      }
      if (progress) progress(passes, static_cast<int>(end), static_cast<int>(visit.size()));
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

std::vector<int> condensePrototypesOneByOne(const cv::Mat& descriptors,
                                            const std::vector<int>& labels, int class_count,
                                            const CondensingParams& params) {
  params.validate();
  checkInput(descriptors, labels, class_count);
  const float factor = static_cast<float>((1 + params.margin) * (1 + params.margin));
  const std::vector<int> order = shuffledRows(descriptors.rows, params.seed);
  std::vector<bool> is_prototype(descriptors.rows, false);
  std::vector<int> prototypes = {order[0]};
  is_prototype[order[0]] = true;
  std::vector<float> d(class_count);
  for (bool grew = true; grew;) {
    grew = false;
    for (int row : order) {
      if (is_prototype[row]) continue;
      std::fill(d.begin(), d.end(), kFar);
      for (int p : prototypes) {
        d[labels[p] - 1] = std::min(d[labels[p] - 1], squaredDistance(descriptors, row, p));
      }
      if (!absorbed(d.data(), labels[row] - 1, class_count, factor)) {
        prototypes.push_back(row);
        is_prototype[row] = true;
        grew = true;
      }
    }
  }
  std::sort(prototypes.begin(), prototypes.end());
  return prototypes;
}

}  // namespace ir_terrain::offline::training
