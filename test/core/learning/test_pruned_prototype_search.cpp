#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "../common/simd_levels.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/pruned_prototype_search.h"

namespace ir_terrain::learning {
namespace {

// Rows of clustered data with a falling spread per dimension, like descriptors: a few directions
// carry most of the variance, so the lower bound prunes most rows (and the test sees both the
// pruned and the measured paths).
cv::Mat clusteredRows(int rows, int cols, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  cv::Mat centres(12, cols, CV_32F);
  for (int c = 0; c < centres.rows; ++c) {
    for (int d = 0; d < cols; ++d) centres.at<float>(c, d) = noise(rng) / (1 + d);
  }
  cv::Mat out(rows, cols, CV_32F);
  for (int i = 0; i < rows; ++i) {
    const int c = static_cast<int>(rng() % centres.rows);
    for (int d = 0; d < cols; ++d) {
      out.at<float>(i, d) = centres.at<float>(c, d) + 0.2f * noise(rng) / (1 + 0.3f * d);
    }
  }
  return out;
}

// Brute force in double: the k nearest rows, nearest first (ties by row).
void bruteForce(const cv::Mat& rows, const cv::Mat& queries, int k, cv::Mat& indices,
                cv::Mat& distances) {
  k = std::min(k, rows.rows);
  indices.create(queries.rows, k, CV_32S);
  distances.create(queries.rows, k, CV_32F);
  std::vector<std::pair<double, int>> all(rows.rows);
  for (int i = 0; i < queries.rows; ++i) {
    for (int j = 0; j < rows.rows; ++j) all[j] = {cv::norm(queries.row(i), rows.row(j)), j};
    std::partial_sort(all.begin(), all.begin() + k, all.end());
    for (int j = 0; j < k; ++j) {
      indices.at<int>(i, j) = all[j].second;
      distances.at<float>(i, j) = static_cast<float>(all[j].first);
    }
  }
}

// The first k columns of a brute-force answer for more neighbours: the answer for k (the
// reference is computed once for the largest k; under qemu it was most of these tests' time).
cv::Mat firstColumns(const cv::Mat& m, int k) {
  return m.colRange(0, std::min(k, m.cols));
}

TEST(PrunedPrototypeSearch, AgreesWithBruteForce) {
  for (const int rows : {1, 5, 31, 33, 500, 3001}) {
    for (const int cols : {3, 36}) {
      const cv::Mat data = clusteredRows(rows, cols, 10 + rows);
      const cv::Mat queries = clusteredRows(200, cols, 20 + rows);
      cv::Mat all_indices, all_distances;
      bruteForce(data, queries, 12, all_indices, all_distances);
      for (const bool simd : {true, false}) {
        PrunedSearchParams params;
        params.use_simd = simd;
        PrunedPrototypeSearch search(params);
        search.build(data);
        ASSERT_EQ(search.size(), rows);
        for (const int k : {1, 4, 12}) {
          cv::Mat indices, distances;
          search.knn(queries, k, indices, distances);
          const cv::Mat expected_indices = firstColumns(all_indices, k);
          const cv::Mat expected_distances = firstColumns(all_distances, k);
          ASSERT_EQ(indices.size(), expected_indices.size());
          int mismatches = 0;
          for (int i = 0; i < queries.rows; ++i) {
            for (int j = 0; j < indices.cols; ++j) {
              if (indices.at<int>(i, j) != expected_indices.at<int>(i, j)) ++mismatches;
              EXPECT_NEAR(distances.at<float>(i, j), expected_distances.at<float>(i, j), 1e-5)
                  << "simd " << simd << " rows " << rows << " cols " << cols << " k " << k;
            }
          }
          EXPECT_EQ(mismatches, 0) << "simd " << simd << " rows " << rows << " k " << k;
        }
      }
    }
  }
}

// With a row budget the answer is the nearest of the rows looked at: real rows at their true
// distances, nearest first, never nearer than the exact answer, and the exact answer once the
// budget covers every row. A small budget gives other rows for some queries (it is in effect).
TEST(PrunedPrototypeSearch, RowBudgetGivesTrueDistancesOfRowsLookedAt) {
  const cv::Mat data = clusteredRows(6000, 36, 71);
  const cv::Mat queries = clusteredRows(300, 36, 72);
  const int k = 3;
  cv::Mat exact_indices, exact_distances;
  bruteForce(data, queries, k, exact_indices, exact_distances);
  for (const bool simd : {true, false}) {
    for (const int budget : {1, 200, 1500, 6000 + 8 * 128}) {
      PrunedSearchParams params;
      params.use_simd = simd;
      params.row_budget = budget;
      PrunedPrototypeSearch search(params);
      search.build(data);
      cv::Mat indices, distances;
      search.knn(queries, k, indices, distances);
      int other = 0;
      for (int i = 0; i < queries.rows; ++i) {
        for (int j = 0; j < k; ++j) {
          const int row = indices.at<int>(i, j);
          ASSERT_GE(row, 0);
          ASSERT_LT(row, data.rows);
          const float d = distances.at<float>(i, j);
          EXPECT_NEAR(d, cv::norm(queries.row(i), data.row(row)), 1e-5);
          EXPECT_GE(d, exact_distances.at<float>(i, j) - 1e-5f);
          if (j > 0) {
            EXPECT_GE(d, distances.at<float>(i, j - 1));
          }
          if (row != exact_indices.at<int>(i, j)) ++other;
        }
      }
      SCOPED_TRACE("simd " + std::to_string(simd) + " budget " + std::to_string(budget));
      if (budget >= data.rows) {
        EXPECT_EQ(other, 0);
      } else if (budget <= 200) {
        EXPECT_GT(other, 0);
      }
    }
  }
  PrunedSearchParams negative;
  negative.row_budget = -1;
  EXPECT_THROW(negative.validate(), common::InvalidParameter);
}

// Enough rows for all 8 cells (4 by the second coordinate, 2 by the third), and queries both
// among the rows and far outside them (every cell's gap > 0).
TEST(PrunedPrototypeSearch, AgreesWithBruteForceOverAllCells) {
  const cv::Mat data = clusteredRows(9000, 36, 40);
  cv::Mat queries = clusteredRows(300, 36, 41);
  queries.rowRange(250, 300) *= 4.0;
  cv::Mat all_indices, all_distances;
  bruteForce(data, queries, 5, all_indices, all_distances);
  for (const bool simd : {true, false}) {
    PrunedSearchParams params;
    params.use_simd = simd;
    PrunedPrototypeSearch search(params);
    search.build(data);
    for (const int k : {1, 5}) {
      cv::Mat indices, distances;
      search.knn(queries, k, indices, distances);
      const cv::Mat expected_indices = firstColumns(all_indices, k);
      const cv::Mat expected_distances = firstColumns(all_distances, k);
      EXPECT_EQ(cv::norm(indices, expected_indices, cv::NORM_INF), 0.0) << "simd " << simd;
      EXPECT_LE(cv::norm(distances, expected_distances, cv::NORM_INF), 1e-5) << "simd " << simd;
    }
  }
}

// One or two columns: no cells by the missing coordinates.
TEST(PrunedPrototypeSearch, AgreesWithBruteForceOnOneAndTwoColumns) {
  for (const int cols : {1, 2}) {
    const cv::Mat data = clusteredRows(3000, cols, 50 + cols);
    const cv::Mat queries = clusteredRows(100, cols, 60 + cols);
    PrunedPrototypeSearch search;
    search.build(data);
    cv::Mat indices, distances, expected_indices, expected_distances;
    search.knn(queries, 3, indices, distances);
    bruteForce(data, queries, 3, expected_indices, expected_distances);
    EXPECT_LE(cv::norm(distances, expected_distances, cv::NORM_INF), 1e-5) << cols;
  }
}

// A planted row just next to each query, in whichever cell: it is the nearest.
TEST(PrunedPrototypeSearch, FindsAPlantedNearestRow) {
  cv::Mat data = clusteredRows(6000, 36, 70);
  const cv::Mat queries = clusteredRows(60, 36, 71);
  for (int i = 0; i < queries.rows; ++i) {
    cv::Mat planted = queries.row(i) + 1e-3f;
    planted.copyTo(data.row(i * 97));
  }
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances;
  search.knn(queries, 1, indices, distances);
  for (int i = 0; i < queries.rows; ++i) {
    EXPECT_EQ(indices.at<int>(i, 0), i * 97) << i;
    EXPECT_NEAR(distances.at<float>(i, 0), 6e-3f, 1e-5f) << i;
  }
}

// Points of an integer lattice: many rows at exactly the same distance. Whichever of the tied
// rows comes back, it is at the brute force's distance, and the k answers are distinct rows.
TEST(PrunedPrototypeSearch, TiesGiveTheNearestDistance) {
  std::mt19937 rng(80);
  std::uniform_int_distribution<int> cell(-3, 3);
  cv::Mat data(4000, 12, CV_32F), queries(100, 12, CV_32F);
  for (int i = 0; i < data.rows; ++i) {
    for (int d = 0; d < data.cols; ++d) data.at<float>(i, d) = static_cast<float>(cell(rng));
  }
  for (int i = 0; i < queries.rows; ++i) {
    for (int d = 0; d < queries.cols; ++d) queries.at<float>(i, d) = cell(rng) + 0.5f;
  }
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances, expected_indices, expected_distances;
  search.knn(queries, 4, indices, distances);
  bruteForce(data, queries, 4, expected_indices, expected_distances);
  for (int i = 0; i < queries.rows; ++i) {
    std::set<int> rows;
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(distances.at<float>(i, j), expected_distances.at<float>(i, j), 1e-5) << i;
      const int row = indices.at<int>(i, j);
      EXPECT_NEAR(cv::norm(data.row(row), queries.row(i)), distances.at<float>(i, j), 1e-5) << i;
      rows.insert(row);
    }
    EXPECT_EQ(rows.size(), 4u) << i;
  }
}

// Every row three times, so that copies also straddle the cells' borders: the three copies are
// the three nearest, at distance 0.
TEST(PrunedPrototypeSearch, FindsAllCopiesAcrossCells) {
  const cv::Mat distinct = clusteredRows(3000, 36, 90);
  cv::Mat data;
  cv::vconcat(std::vector<cv::Mat>{distinct, distinct, distinct}, data);
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances;
  search.knn(distinct, 3, indices, distances);
  for (int i = 0; i < distinct.rows; ++i) {
    std::set<int> rows;
    for (int j = 0; j < 3; ++j) {
      EXPECT_FLOAT_EQ(distances.at<float>(i, j), 0.0f) << i;
      rows.insert(indices.at<int>(i, j));
    }
    EXPECT_EQ(rows, (std::set<int>{i, i + 3000, i + 6000})) << i;
  }
}

// A query holding NaN finds nothing (index -1, infinite distance); the others are not
// disturbed by it, whatever order the search visits them in.
TEST(PrunedPrototypeSearch, QueriesHoldingNanFindNothing) {
  const cv::Mat data = clusteredRows(2000, 36, 100);
  cv::Mat queries = clusteredRows(40, 36, 101);
  for (int i = 0; i < queries.rows; i += 7) {
    queries.at<float>(i, i % 36) = std::numeric_limits<float>::quiet_NaN();
  }
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances, expected_indices, expected_distances;
  search.knn(queries, 2, indices, distances);
  bruteForce(data, queries, 2, expected_indices, expected_distances);
  for (int i = 0; i < queries.rows; ++i) {
    for (int j = 0; j < 2; ++j) {
      if (i % 7 == 0) {
        EXPECT_EQ(indices.at<int>(i, j), -1) << i;
        EXPECT_TRUE(std::isinf(distances.at<float>(i, j))) << i;
      } else {
        EXPECT_EQ(indices.at<int>(i, j), expected_indices.at<int>(i, j)) << i;
      }
    }
  }
}

TEST(PrunedPrototypeSearch, FindsExactCopiesAndDuplicates) {
  cv::Mat data = clusteredRows(400, 36, 3);
  data.row(7).copyTo(data.row(300));  // a duplicate pair
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances;
  search.knn(data.rowRange(0, 100), 1, indices, distances);
  for (int i = 0; i < 100; ++i) {
    EXPECT_FLOAT_EQ(distances.at<float>(i, 0), 0.0f) << i;
    if (i != 7) {
      EXPECT_EQ(indices.at<int>(i, 0), i);
    }
  }
  search.knn(data.row(7), 2, indices, distances);
  EXPECT_EQ(std::min(indices.at<int>(0, 0), indices.at<int>(0, 1)), 7);
  EXPECT_EQ(std::max(indices.at<int>(0, 0), indices.at<int>(0, 1)), 300);
  EXPECT_FLOAT_EQ(distances.at<float>(0, 1), 0.0f);
}

TEST(PrunedPrototypeSearch, ReadsQueriesThatAreNotContinuous) {
  const cv::Mat data = clusteredRows(300, 36, 4);
  const cv::Mat wide = clusteredRows(50, 40, 5);
  const cv::Mat queries = wide.colRange(2, 38);  // a view: rows are 40 floats apart
  ASSERT_FALSE(queries.isContinuous());
  PrunedPrototypeSearch search;
  search.build(data);
  cv::Mat indices, distances, expected_indices, expected_distances;
  search.knn(queries, 3, indices, distances);
  bruteForce(data, queries.clone(), 3, expected_indices, expected_distances);
  EXPECT_EQ(cv::norm(indices, expected_indices, cv::NORM_INF), 0.0);
}

TEST(PrunedPrototypeSearch, CapsKAndRefusesBadInput) {
  PrunedPrototypeSearch search;
  cv::Mat indices, distances;
  EXPECT_THROW(search.knn(cv::Mat::zeros(1, 36, CV_32F), 1, indices, distances),
               common::InvalidInput);
  EXPECT_THROW(search.build(cv::Mat()), common::InvalidInput);
  EXPECT_THROW(search.build(cv::Mat::zeros(3, 36, CV_64F)), common::InvalidInput);
  search.build(clusteredRows(3, 36, 6));
  search.knn(clusteredRows(4, 36, 7), 10, indices, distances);
  EXPECT_EQ(indices.cols, 3);
  EXPECT_EQ(indices.rows, 4);
  EXPECT_THROW(search.knn(cv::Mat::zeros(2, 64, CV_32F), 1, indices, distances),
               common::InvalidInput);
  EXPECT_THROW(search.knn(cv::Mat::zeros(2, 36, CV_64F), 1, indices, distances),
               common::InvalidInput);
  search.knn(cv::Mat(0, 36, CV_32F), 1, indices, distances);
  EXPECT_EQ(indices.rows, 0);
  PrunedSearchParams bad;
  bad.bound_dims = 0;
  EXPECT_THROW(PrunedPrototypeSearch{bad}, common::InvalidParameter);
  bad.bound_dims = 17;
  EXPECT_THROW(PrunedPrototypeSearch{bad}, common::InvalidParameter);
}

// Every SIMD level this machine runs (the kernels are chosen at build()), exact and with a
// row budget: the brute force's answer, and the same rows at every level.
TEST(PrunedPrototypeSearch, EverySimdLevelAgreesWithBruteForce) {
  const cv::Mat data = clusteredRows(3001, 36, 50);
  const cv::Mat queries = clusteredRows(200, 36, 51);
  const int k = 4;
  cv::Mat expected_indices, expected_distances;
  bruteForce(data, queries, k, expected_indices, expected_distances);
  for (const int budget : {0, 500}) {
    cv::Mat first;
    for (const common::SimdLevel level : common::supportedSimdLevels()) {
      SCOPED_TRACE(std::string(common::simdLevelName(level)) + " budget " + std::to_string(budget));
      PrunedSearchParams params;
      params.row_budget = budget;
      PrunedPrototypeSearch search(params);
      {
        common::ScopedSimdLevel scoped(level);
        search.build(data);
      }
      cv::Mat indices, distances;
      search.knn(queries, k, indices, distances);
      if (budget == 0) {
        EXPECT_EQ(cv::countNonZero(indices != expected_indices), 0);
        EXPECT_LE(cv::norm(distances, expected_distances, cv::NORM_INF), 1e-5);
      }
      if (first.empty()) first = indices.clone();
      EXPECT_EQ(cv::countNonZero(indices != first), 0);
    }
  }
}

}  // namespace
}  // namespace ir_terrain::learning
