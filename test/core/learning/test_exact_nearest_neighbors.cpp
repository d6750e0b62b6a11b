#include <gtest/gtest.h>

#include <random>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/exact_nearest_neighbors.h"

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

TEST(ExactNearestNeighbors, AgreesWithBruteForce) {
  for (const bool simd : {true, false}) {
    for (const int rows : {1, 5, 31, 33, 500, 3001}) {
      for (const int cols : {3, 36}) {
        const cv::Mat data = clusteredRows(rows, cols, 10 + rows);
        const cv::Mat queries = clusteredRows(200, cols, 20 + rows);
        ExactSearchParams params;
        params.use_simd = simd;
        ExactNearestNeighbors search(params);
        search.build(data);
        ASSERT_EQ(search.size(), rows);
        for (const int k : {1, 4, 12}) {
          cv::Mat indices, distances, expected_indices, expected_distances;
          search.knn(queries, k, indices, distances);
          bruteForce(data, queries, k, expected_indices, expected_distances);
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

TEST(ExactNearestNeighbors, FindsExactCopiesAndDuplicates) {
  cv::Mat data = clusteredRows(400, 36, 3);
  data.row(7).copyTo(data.row(300));  // a duplicate pair
  ExactNearestNeighbors search;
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

TEST(ExactNearestNeighbors, ReadsQueriesThatAreNotContinuous) {
  const cv::Mat data = clusteredRows(300, 36, 4);
  const cv::Mat wide = clusteredRows(50, 40, 5);
  const cv::Mat queries = wide.colRange(2, 38);  // a view: rows are 40 floats apart
  ASSERT_FALSE(queries.isContinuous());
  ExactNearestNeighbors search;
  search.build(data);
  cv::Mat indices, distances, expected_indices, expected_distances;
  search.knn(queries, 3, indices, distances);
  bruteForce(data, queries.clone(), 3, expected_indices, expected_distances);
  EXPECT_EQ(cv::norm(indices, expected_indices, cv::NORM_INF), 0.0);
}

TEST(ExactNearestNeighbors, CapsKAndRefusesBadInput) {
  ExactNearestNeighbors search;
  cv::Mat indices, distances;
  EXPECT_THROW(search.knn(cv::Mat::zeros(1, 36, CV_32F), 1, indices, distances), InvalidInput);
  EXPECT_THROW(search.build(cv::Mat()), InvalidInput);
  EXPECT_THROW(search.build(cv::Mat::zeros(3, 36, CV_64F)), InvalidInput);
  search.build(clusteredRows(3, 36, 6));
  search.knn(clusteredRows(4, 36, 7), 10, indices, distances);
  EXPECT_EQ(indices.cols, 3);
  EXPECT_EQ(indices.rows, 4);
  EXPECT_THROW(search.knn(cv::Mat::zeros(2, 64, CV_32F), 1, indices, distances), InvalidInput);
  EXPECT_THROW(search.knn(cv::Mat::zeros(2, 36, CV_64F), 1, indices, distances), InvalidInput);
  search.knn(cv::Mat(0, 36, CV_32F), 1, indices, distances);
  EXPECT_EQ(indices.rows, 0);
  ExactSearchParams bad;
  bad.bound_dims = 0;
  EXPECT_THROW(ExactNearestNeighbors{bad}, InvalidParameter);
  bad.bound_dims = 17;
  EXPECT_THROW(ExactNearestNeighbors{bad}, InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::learning
