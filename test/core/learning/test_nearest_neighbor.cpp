#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/offline/training/training_set.h"

namespace ir_terrain::learning {
namespace {

// Three well-separated Gaussian clusters in 36-D, one per class, plus their labels.
void clusters(int per_class, double spread, std::uint32_t seed, cv::Mat& descriptors,
              std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(spread));
  descriptors.create(3 * per_class, 36, CV_32F);
  labels.clear();
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < per_class; ++i) {
      float* row = descriptors.ptr<float>(c * per_class + i);
      for (int d = 0; d < 36; ++d) row[d] = (d % 3 == c ? 1.0f : 0.0f) + noise(rng);
      labels.push_back(c + 1);
    }
  }
}

TEST(NearestNeighborClassifier, ReturnsThePlantedNearestPoint) {
  cv::Mat descriptors;
  std::vector<int> labels;
  clusters(200, 0.05, 3, descriptors, labels);
  NearestNeighborClassifier nn;
  nn.train(descriptors, labels, 3);
  // Queries that are copies of training rows get exactly their label at full strength.
  cv::Mat queries = descriptors.rowRange(0, 600).clone(), m;
  nn.classify(queries, m);
  ASSERT_EQ(m.rows, 600);
  ASSERT_EQ(m.cols, 3);
  for (int i = 0; i < 600; i += 37) {
    EXPECT_NEAR(m.at<float>(i, labels[i] - 1), 1.0f, 1e-5) << i;
    for (int c = 0; c < 3; ++c) {
      if (c != labels[i] - 1) {
        EXPECT_EQ(m.at<float>(i, c), 0.0f);
      }
    }
  }
  // A planted point that lies closest to one particular training row takes that row's class.
  cv::Mat planted = descriptors.row(450).clone();
  planted.at<float>(0, 0) += 0.001f;
  nn.classify(planted, m);
  EXPECT_GT(m.at<float>(0, labels[450] - 1), 0.99f);
}

TEST(NearestNeighborClassifier, StrengthFallsWithDistance) {
  cv::Mat descriptors;
  std::vector<int> labels;
  clusters(100, 0.05, 4, descriptors, labels);
  NearestNeighborClassifier nn;
  nn.train(descriptors, labels, 3);
  EXPECT_GT(nn.typicalDistance(), 0.0);
  // Move a query away from a training point along one axis: the strength must fall
  // monotonically and follow the documented Gaussian of the distance.
  float previous = 2.0f;
  for (double offset : {0.0, 0.1, 0.2, 0.4, 0.8}) {
    cv::Mat q = descriptors.row(10).clone();
    q.at<float>(0, 35) += static_cast<float>(offset);
    cv::Mat m;
    nn.classify(q, m);
    const float s = m.at<float>(0, labels[10] - 1);
    EXPECT_LE(s, previous);
    previous = s;
  }
  EXPECT_LT(previous, 0.5f);
  const double d0 = nn.typicalDistance();
  EXPECT_NEAR(nn.strength(d0), std::exp(-1.0 / (2 * 1.5 * 1.5)), 1e-12);
  EXPECT_NEAR(nn.strength(0.0), 1.0, 1e-12);
}

TEST(NearestNeighborClassifier, RefusesBadInput) {
  NearestNeighborClassifier nn;
  cv::Mat m;
  EXPECT_THROW(nn.classify(cv::Mat::zeros(2, 36, CV_32F), m), common::InvalidInput);  // untrained
  cv::Mat descriptors;
  std::vector<int> labels;
  clusters(10, 0.05, 5, descriptors, labels);
  nn.train(descriptors, labels, 3);
  EXPECT_THROW(nn.classify(cv::Mat::zeros(2, 64, CV_32F), m), common::InvalidInput);
  EXPECT_THROW(nn.classify(cv::Mat::zeros(2, 36, CV_64F), m), common::InvalidInput);
  labels[3] = 7;
  EXPECT_THROW(nn.train(descriptors, labels, 3), common::InvalidInput);
  NearestNeighborParams p;
  p.sigma_factor = -1;
  EXPECT_THROW(NearestNeighborClassifier{p}, common::InvalidParameter);
}

TEST(Editing, RemovesPlantedOutliersAndKeepsCleanClusters) {
  offline::training::TrainingSet set;
  clusters(300, 0.05, 6, set.descriptors, set.labels);
  // Plant 30 outliers: points deep inside one cluster labelled as another class.
  std::vector<int> planted;
  for (int i = 0; i < 30; ++i) {
    const int row = i * 29 + 5;
    set.labels[row] = set.labels[row] % 3 + 1;
    planted.push_back(row);
  }
  offline::training::EditingReport report;
  const offline::training::EditingParams params{5, 3};
  const offline::training::TrainingSet edited =
      offline::training::editTrainingSet(set, params, &report);
  // Every planted outlier is gone; nearly every clean feature stays.
  for (int row : planted) {
    const cv::Mat d = set.descriptors.row(row);
    for (int i = 0; i < edited.size(); ++i) {
      ASSERT_GT(cv::norm(edited.descriptors.row(i), d), 0.0) << "outlier " << row << " kept";
    }
  }
  EXPECT_GE(edited.size(), 900 - 30 - 10);
  EXPECT_EQ(report.before[0] + report.before[1] + report.before[2], 900);
  EXPECT_EQ(report.after[0] + report.after[1] + report.after[2], edited.size());
  EXPECT_THROW(offline::training::editTrainingSet(set, offline::training::EditingParams{5, 6}),
               common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::learning
