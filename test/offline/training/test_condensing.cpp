#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/learning/pruned_prototype_search.h"
#include "ir_terrain/offline/training/classifier_training.h"
#include "ir_terrain/offline/training/condensing.h"

namespace ir_terrain::offline::training {
namespace {

// Two tight, far-apart Gaussian clusters in 36-D: class 1 around 0, class 2 around 0.5 in
// every dimension.
void twoClusters(int per_class, std::uint32_t seed, cv::Mat& descriptors,
                 std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  descriptors.create(2 * per_class, 36, CV_32F);
  labels.clear();
  for (int i = 0; i < 2 * per_class; ++i) {
    const int c = i < per_class ? 0 : 1;
    for (int d = 0; d < 36; ++d) descriptors.at<float>(i, d) = 0.5f * c + noise(rng);
    labels.push_back(c + 1);
  }
}

// Points spread evenly over the square [-1, 1]^2: class 1 left of x = 0, class 2 right of it.
void halfPlanes(int count, std::uint32_t seed, cv::Mat& points, std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  points.create(count, 2, CV_32F);
  labels.clear();
  for (int i = 0; i < count; ++i) {
    points.at<float>(i, 0) = uniform(rng);
    points.at<float>(i, 1) = uniform(rng);
    labels.push_back(points.at<float>(i, 0) < 0 ? 1 : 2);
  }
}

// `classes` Gaussian blobs in `dims` dimensions whose centres lie half a standard deviation apart
// in every coordinate: classes that overlap, so that many features become prototypes.
void overlappingBlobs(int count, int dims, int classes, std::uint32_t seed, cv::Mat& descriptors,
                      std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  descriptors.create(count, dims, CV_32F);
  labels.clear();
  for (int i = 0; i < count; ++i) {
    const int c = i % classes;
    for (int d = 0; d < dims; ++d) descriptors.at<float>(i, d) = 0.5f * c + noise(rng);
    labels.push_back(c + 1);
  }
}

// The label of each query's nearest row of `rows`.
std::vector<int> nearestLabels(const cv::Mat& rows, const std::vector<int>& labels,
                               const cv::Mat& queries) {
  learning::PrunedPrototypeSearch search;
  search.build(rows);
  cv::Mat indices, distances;
  search.knn(queries, 1, indices, distances);
  std::vector<int> out(queries.rows);
  for (int i = 0; i < queries.rows; ++i) out[i] = labels[indices.at<int>(i, 0)];
  return out;
}

void selectRows(const cv::Mat& rows, const std::vector<int>& labels, const std::vector<int>& chosen,
                cv::Mat& out_rows, std::vector<int>& out_labels) {
  out_rows.create(static_cast<int>(chosen.size()), rows.cols, CV_32F);
  out_labels.clear();
  for (size_t i = 0; i < chosen.size(); ++i) {
    rows.row(chosen[i]).copyTo(out_rows.row(static_cast<int>(i)));
    out_labels.push_back(labels[chosen[i]]);
  }
}

TEST(Condensing, TwoCleanClustersCondenseToFewPrototypesAndClassifyTheSame) {
  cv::Mat descriptors;
  std::vector<int> labels;
  twoClusters(500, 1, descriptors, labels);
  for (const double margin : {0.0, 0.1}) {
    CondensingReport report;
    const std::vector<int> chosen =
        condensePrototypes(descriptors, labels, 3, CondensingParams{margin, 1}, &report);
    EXPECT_GE(chosen.size(), 2u);
    EXPECT_LE(chosen.size(), 6u) << "margin " << margin;
    EXPECT_GE(report.after[0], 1);
    EXPECT_GE(report.after[1], 1);
    EXPECT_EQ(report.before[0], 500);
    EXPECT_EQ(report.before[1], 500);
    EXPECT_EQ(report.after[0] + report.after[1] + report.after[2], static_cast<int>(chosen.size()));
    EXPECT_GE(report.passes, 2);  // the last pass finds nothing to add
    EXPECT_TRUE(std::is_sorted(chosen.begin(), chosen.end()));

    cv::Mat prototypes, fresh;
    std::vector<int> prototype_labels, fresh_labels;
    selectRows(descriptors, labels, chosen, prototypes, prototype_labels);
    twoClusters(300, 2, fresh, fresh_labels);
    EXPECT_EQ(nearestLabels(prototypes, prototype_labels, fresh),
              nearestLabels(descriptors, labels, fresh));
    EXPECT_EQ(nearestLabels(prototypes, prototype_labels, fresh), fresh_labels);
  }
}

TEST(Condensing, KeepsAPlantedBoundary) {
  cv::Mat points;
  std::vector<int> labels;
  halfPlanes(3000, 3, points, labels);
  CondensingReport report;
  const std::vector<int> chosen =
      condensePrototypes(points, labels, 3, CondensingParams{0.0, 1}, &report);
  cv::Mat prototypes;
  std::vector<int> prototype_labels;
  selectRows(points, labels, chosen, prototypes, prototype_labels);

  // Hart's rule: the prototypes classify every training point as labelled.
  EXPECT_EQ(nearestLabels(prototypes, prototype_labels, points), labels);
  // Far fewer points, and nearly all of them along the border.
  EXPECT_LT(prototypes.rows, 3000 / 5);
  int near_border = 0;
  for (int i = 0; i < prototypes.rows; ++i)
    near_border += std::abs(prototypes.at<float>(i, 0)) < 0.1f;
  EXPECT_GT(near_border, prototypes.rows * 3 / 4) << near_border << " of " << prototypes.rows;
  // The whole border is kept, from both sides: each tenth of it has prototypes of both classes
  // within 0.1 of x = 0.
  for (int bin = 0; bin < 10; ++bin) {
    bool left = false, right = false;
    for (int i = 0; i < prototypes.rows; ++i) {
      const float x = prototypes.at<float>(i, 0), y = prototypes.at<float>(i, 1);
      if (static_cast<int>((y + 1) * 5) != bin || std::abs(x) >= 0.1f) continue;
      (x < 0 ? left : right) = true;
    }
    EXPECT_TRUE(left && right) << "bin " << bin;
  }
  // New points are classified as the whole set classifies them (and nearly as the truth).
  cv::Mat fresh;
  std::vector<int> fresh_labels;
  halfPlanes(2000, 4, fresh, fresh_labels);
  const std::vector<int> condensed = nearestLabels(prototypes, prototype_labels, fresh);
  const std::vector<int> full = nearestLabels(points, labels, fresh);
  int same = 0, right = 0;
  for (int i = 0; i < fresh.rows; ++i) {
    same += condensed[i] == full[i];
    right += condensed[i] == fresh_labels[i];
  }
  EXPECT_GE(same, 2000 * 97 / 100);
  EXPECT_GE(right, 2000 * 97 / 100);

  // A margin keeps more of the border.
  const std::vector<int> wider = condensePrototypes(points, labels, 3, CondensingParams{0.3, 1});
  EXPECT_GT(wider.size(), chosen.size() * 5 / 4);
}

// Overlapping classes keep more than a chunk of prototypes over several passes, so that the
// chunked index searches, the rebuilds, the one-by-one comparisons since a rebuild and the later
// passes' checks against the prototypes added since all take part: together they give what
// comparing each feature with every prototype gives.
TEST(Condensing, GivesWhatComparingWithEveryPrototypeGives) {
  for (const int dims : {8, 36}) {
    cv::Mat descriptors;
    std::vector<int> labels;
    overlappingBlobs(2500, dims, 3, 11, descriptors, labels);
    for (const double margin : {0.0, 0.2}) {
      CondensingReport report;
      const std::vector<int> fast =
          condensePrototypes(descriptors, labels, 3, CondensingParams{margin, 3}, &report);
      EXPECT_EQ(fast,
                condensePrototypesOneByOne(descriptors, labels, 3, CondensingParams{margin, 3}))
          << dims << " dimensions, margin " << margin;
      EXPECT_GT(fast.size(), 1100u) << "fewer prototypes than a chunk of features";
      EXPECT_GE(report.passes, 3);
    }
  }
}

TEST(Condensing, IsRepeatableAndDependsOnTheSeed) {
  cv::Mat points;
  std::vector<int> labels;
  halfPlanes(1000, 5, points, labels);
  const std::vector<int> a = condensePrototypes(points, labels, 3, CondensingParams{0.1, 7});
  EXPECT_EQ(condensePrototypes(points, labels, 3, CondensingParams{0.1, 7}), a);
  EXPECT_NE(condensePrototypes(points, labels, 3, CondensingParams{0.1, 8}), a);
}

TEST(Condensing, RefusesBadInput) {
  cv::Mat points;
  std::vector<int> labels;
  halfPlanes(50, 6, points, labels);
  EXPECT_THROW(condensePrototypes(points, labels, 3, CondensingParams{-0.1, 1}),
               common::InvalidParameter);
  EXPECT_THROW(condensePrototypes(cv::Mat(), {}, 3, CondensingParams{}), common::InvalidInput);
  std::vector<int> short_labels(labels.begin(), labels.begin() + 10);
  EXPECT_THROW(condensePrototypes(points, short_labels, 3, CondensingParams{}),
               common::InvalidInput);
  labels[3] = 4;
  EXPECT_THROW(condensePrototypes(points, labels, 3, CondensingParams{}), common::InvalidInput);
}

// Trained through the shared entry point, the NN keeps the prototypes and measures d0 from every
// training feature to its nearest prototype other than itself.
TEST(Condensing, NearestNeighborOnPrototypesMeasuresD0OnTheTrainingFeatures) {
  TrainingSet set;
  halfPlanes(2000, 7, set.descriptors, set.labels);
  ClassifierTrainingParams params;
  params.classifier = learning::ClassifierKind::kNearestNeighbor;
  CondensingReport report;
  const auto classifier = trainClassifier(set, params, {}, nullptr, &report);
  const auto& nn = dynamic_cast<const learning::NearestNeighborClassifier&>(*classifier);
  ASSERT_EQ(nn.descriptors().rows, report.after[0] + report.after[1]);
  ASSERT_LT(nn.descriptors().rows, set.size() / 3);

  std::vector<double> nearest;
  for (int i = 0; i < set.size(); ++i) {
    double best = 1e30;
    for (int j = 0; j < nn.descriptors().rows; ++j) {
      const double d = cv::norm(set.descriptors.row(i), nn.descriptors().row(j));
      if (d > 0) best = std::min(best, d);
    }
    nearest.push_back(best);
  }
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  EXPECT_NEAR(nn.typicalDistance(), nearest[nearest.size() / 2], 1e-6);

  params.condense = false;
  const auto full = trainClassifier(set, params);
  EXPECT_EQ(dynamic_cast<const learning::NearestNeighborClassifier&>(*full).descriptors().rows,
            set.size());
  // Prototypes lie farther apart than the features of the whole set.
  EXPECT_GT(nn.typicalDistance(),
            2 * dynamic_cast<const learning::NearestNeighborClassifier&>(*full).typicalDistance());
}

// Eight classes (blobs around eight centres in descriptor space) with each classifier: the
// MLP's output layer and the NN's memberships follow the training set's class set.
TEST(ClassifierTraining, EightClassesWithEveryClassifier) {
  std::vector<common::TerrainClassInfo> classes;
  for (int c = 1; c <= 8; ++c)
    classes.push_back({"c" + std::to_string(c), common::paletteColor(c)});
  const auto blobs = [&](int per_class, std::uint32_t seed) {
    TrainingSet set;
    set.classes = common::ClassSet(classes);
    cv::RNG centres(11), rng(seed);
    cv::Mat centre(8, 36, CV_32F);
    centres.fill(centre, cv::RNG::UNIFORM, -0.5, 0.5);
    for (int c = 0; c < 8; ++c) {
      for (int i = 0; i < per_class; ++i) {
        cv::Mat row(1, 36, CV_32F);
        rng.fill(row, cv::RNG::NORMAL, 0.0, 0.12);
        set.descriptors.push_back(cv::Mat(centre.row(c) + row));
        set.labels.push_back(c + 1);
      }
    }
    return set;
  };
  const TrainingSet train = blobs(50, 1), test = blobs(30, 2);
  for (const auto kind : {learning::ClassifierKind::kNearestNeighbor,
                          learning::ClassifierKind::kMlpRprop, learning::ClassifierKind::kMlpLm}) {
    ClassifierTrainingParams params;
    params.classifier = kind;
    params.options.max_epochs = kind == learning::ClassifierKind::kMlpLm ? 10 : 100;
    // Smaller than the method's 40-20: LM's solve stays quick (also under qemu, arm64's CI).
    params.hidden_layers = {12};
    CondensingReport report;
    const auto classifier = trainClassifier(train, params, {}, nullptr, &report);
    EXPECT_EQ(classifier->classCount(), 8) << toString(kind);
    if (kind == learning::ClassifierKind::kNearestNeighbor) {
      ASSERT_EQ(report.after.size(), 8u);
      for (int c = 0; c < 8; ++c) EXPECT_GE(report.after[c], 1) << "class " << c + 1;
    }
    const offline::evaluation::ConfusionMatrix confusion = scoreFeatures(*classifier, test);
    EXPECT_EQ(confusion.classes().size(), 8);
    EXPECT_GT(confusion.accuracy(), 0.9) << toString(kind) << "\n" << confusion.format();
    for (int c = 1; c <= 8; ++c) EXPECT_GT(confusion.recall(c), 0.7) << toString(kind) << " " << c;
  }
  // A label outside the set's classes is refused by every trainer, not written past a matrix.
  TrainingSet wrong = train;
  wrong.labels[5] = 9;
  for (const auto kind : {learning::ClassifierKind::kNearestNeighbor,
                          learning::ClassifierKind::kMlpRprop, learning::ClassifierKind::kMlpLm}) {
    ClassifierTrainingParams params;
    params.classifier = kind;
    EXPECT_THROW(trainClassifier(wrong, params), common::InvalidInput) << toString(kind);
  }
}

TEST(TrainingSet, SampleKeepsEveryClassesShare) {
  TrainingSet set;
  for (int i = 0; i < 1600; ++i) {
    set.descriptors.push_back(cv::Mat(1, 36, CV_32F, cv::Scalar(i)));
    set.labels.push_back(i < 1000 ? 1 : (i < 1500 ? 2 : 3));
  }
  const TrainingSet sample = sampleTrainingSet(set, 320, 7);
  EXPECT_EQ(sample.countPerClass(), (std::vector<int>{200, 100, 20}));
  // Rows of the set, each once, with their own labels.
  std::vector<bool> seen(set.size(), false);
  for (int i = 0; i < sample.size(); ++i) {
    const int row = static_cast<int>(sample.descriptors.at<float>(i, 0));
    ASSERT_FALSE(seen[row]) << row;
    seen[row] = true;
    EXPECT_EQ(sample.labels[i], set.labels[row]);
  }
  const auto rowsOf = [](const TrainingSet& s) {
    std::vector<float> rows;
    for (int i = 0; i < s.size(); ++i) rows.push_back(s.descriptors.at<float>(i, 0));
    return rows;
  };
  EXPECT_EQ(rowsOf(sampleTrainingSet(set, 320, 7)), rowsOf(sample)) << "the same seed, the same";
  EXPECT_NE(rowsOf(sampleTrainingSet(set, 320, 8)), rowsOf(sample));
  EXPECT_EQ(sampleTrainingSet(set, 5000, 7).size(), set.size()) << "fewer than the cap: all";
  EXPECT_EQ(sampleTrainingSet(set, 10, 7).countPerClass()[2], 1) << "a class keeps one";
  EXPECT_THROW(sampleTrainingSet(set, 0, 7), common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::offline::training
