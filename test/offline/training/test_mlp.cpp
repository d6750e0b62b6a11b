#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/offline/training/levenberg_marquardt_trainer.h"
#include "ir_terrain/offline/training/mlp_training.h"
#include "ir_terrain/offline/training/rprop_trainer.h"

namespace ir_terrain::offline::training {
namespace {

/// Runs f and returns the message of the exception E it must throw.
template <typename E, typename F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

#define EXPECT_THROW_WITH(E, statement, fragment)                    \
  do {                                                               \
    const std::string message = messageOf<E>([&] { statement; });    \
    EXPECT_NE(message.find(fragment), std::string::npos) << message; \
  } while (0)

Eigen::MatrixXd randomMatrix(int rows, int cols, std::uint32_t seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = scale * (rng() / 4294967296.0 * 2.0 - 1.0);
  }
  return m;
}

/// Targets in {0, 1} one-hot of a random class per row.
Eigen::MatrixXd randomOneHot(int rows, int classes, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(rows, classes);
  for (int i = 0; i < rows; ++i) t(i, rng() % classes) = 1.0;
  return t;
}

void xorData(Eigen::MatrixXd& X, Eigen::MatrixXd& T) {
  X.resize(4, 2);
  X << 0, 0, 0, 1, 1, 0, 1, 1;
  T.resize(4, 1);
  T << 0, 1, 1, 0;
}

constexpr double kPi = 3.14159265358979323846;

/// The two-spiral problem (Lang & Witbrock 1988): 2 x 100 points, label column 0 = spiral 1.
void twoSpirals(Eigen::MatrixXd& X, Eigen::MatrixXd& T) {
  const int n = 100;
  X.resize(2 * n, 2);
  T = Eigen::MatrixXd::Zero(2 * n, 1);
  for (int i = 0; i < n; ++i) {
    const double angle = i * kPi / 16.0 * 97.0 / n;
    const double radius = 6.5 * (104.0 - i * 97.0 / n) / 104.0;
    X.row(2 * i) << radius * std::sin(angle), radius * std::cos(angle);
    X.row(2 * i + 1) << -radius * std::sin(angle), -radius * std::cos(angle);
    T(2 * i, 0) = 1.0;
  }
}

double accuracyOneOutput(const learning::Mlp& mlp, const Eigen::MatrixXd& X,
                         const Eigen::MatrixXd& T) {
  const Eigen::MatrixXd Y = mlp.forward(mlp.standardize(X));
  int right = 0;
  for (int i = 0; i < X.rows(); ++i) right += (Y(i, 0) > 0.5) == (T(i, 0) > 0.5);
  return double(right) / X.rows();
}

learning::Mlp initializedMlp(std::vector<int> sizes, std::uint32_t seed) {
  learning::Mlp mlp(std::move(sizes));
  mlp.initialize(seed);
  return mlp;
}

// --- Model ------------------------------------------------------------------------------------

TEST(Mlp, ShapeAndWeightCount) {
  const learning::Mlp mlp;
  EXPECT_EQ(mlp.layerSizes(), (std::vector<int>{36, 40, 20, 3}));
  EXPECT_EQ(mlp.inputSize(), 36);
  EXPECT_EQ(mlp.outputSize(), 3);
  EXPECT_EQ(mlp.numWeights(), 36 * 40 + 40 + 40 * 20 + 20 + 20 * 3 + 3);
  EXPECT_EQ(mlp.weights().size(), 2363);
  EXPECT_FALSE(mlp.isInitialized());
}

TEST(Mlp, RefusesBadShapes) {
  EXPECT_THROW_WITH(common::InvalidParameter, learning::Mlp({36}), "layer_sizes");
  EXPECT_THROW_WITH(common::InvalidParameter, learning::Mlp({36, 0, 3}), "layer_sizes[1] = 0");
  learning::Mlp mlp({2, 3, 1});
  EXPECT_THROW_WITH(common::InvalidInput, mlp.setWeights(Eigen::VectorXd::Zero(5)), "13");
  EXPECT_THROW_WITH(common::InvalidInput, mlp.forward(Eigen::MatrixXd::Zero(4, 3)), "3 columns");
  EXPECT_THROW_WITH(common::InvalidInput,
                    mlp.sumSquaredError(Eigen::MatrixXd::Zero(4, 2), Eigen::MatrixXd::Zero(3, 1)),
                    "3 x 1");
  EXPECT_THROW_WITH(common::InvalidParameter,
                    mlp.setStandardization(Eigen::VectorXd::Zero(2), Eigen::Vector2d(1.0, 0.0)),
                    "scale[1] = 0");
  EXPECT_THROW_WITH(common::InvalidInput,
                    mlp.setStandardization(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3)),
                    "3");
}

TEST(Mlp, InitializationIsDeterministicAndPortable) {
  learning::Mlp a, b, c;
  a.initialize(7);
  b.initialize(7);
  c.initialize(8);
  EXPECT_TRUE(a.isInitialized());
  EXPECT_EQ(a.weights(), b.weights());
  EXPECT_NE(a.weights(), c.weights());
  // Values come from raw mt19937 output, so they are fixed across platforms.
  learning::Mlp d({2, 1});
  d.initialize(1);
  std::mt19937 rng(1);
  const std::uint32_t hi = rng() >> 5, lo = rng() >> 6;
  const double u = (hi * 67108864.0 + lo) / 9007199254740992.0;
  EXPECT_DOUBLE_EQ(d.weights()[0], std::sqrt(1.5) * (2 * u - 1));
  // Range of the first layer is sqrt(3 / 36).
  EXPECT_LE(a.weights().head(36 * 40 + 40).cwiseAbs().maxCoeff(), std::sqrt(3.0 / 36));
  EXPECT_GT(a.weights().head(36 * 40 + 40).cwiseAbs().maxCoeff(), 0.9 * std::sqrt(3.0 / 36));
}

TEST(Mlp, FitStandardization) {
  learning::Mlp mlp({3, 2});
  Eigen::MatrixXd X(4, 3);
  X << 1, 5, 2, 3, 5, -2, 5, 5, 2, 7, 5, -2;
  mlp.fitStandardization(X);
  EXPECT_NEAR(mlp.inputMean()[0], 4.0, 1e-12);
  EXPECT_NEAR(mlp.inputScale()[0], std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(mlp.inputScale()[1], 1e-8, 1e-20);  // constant column floored
  EXPECT_NEAR(mlp.inputScale()[2], 2.0, 1e-12);
  const Eigen::MatrixXd S = mlp.standardize(X);
  EXPECT_NEAR(S.col(0).mean(), 0.0, 1e-12);
  EXPECT_NEAR(S.col(2).squaredNorm() / 4, 1.0, 1e-12);
  EXPECT_THROW_WITH(common::InvalidInput, mlp.fitStandardization(Eigen::MatrixXd(0, 3)), "0 x 3");
}

TEST(Mlp, PredictFloatAgreesWithForwardDouble) {
  learning::Mlp mlp = initializedMlp({36, 40, 20, 3}, 3);
  const Eigen::MatrixXd X = randomMatrix(1000, 36, 11, 2.0).array() + 0.5;
  mlp.fitStandardization(randomMatrix(200, 36, 12, 1.5));
  const Eigen::MatrixXd Y = mlp.forward(mlp.standardize(X));
  cv::Mat descriptors(1000, 36, CV_32F);
  for (int i = 0; i < 1000; ++i) {
    for (int j = 0; j < 36; ++j) descriptors.at<float>(i, j) = static_cast<float>(X(i, j));
  }
  cv::Mat memberships;
  mlp.predict(descriptors, memberships);
  ASSERT_EQ(memberships.type(), CV_32F);
  ASSERT_EQ(memberships.rows, 1000);
  ASSERT_EQ(memberships.cols, 3);
  double worst = 0;
  for (int i = 0; i < 1000; ++i) {
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, std::abs(memberships.at<float>(i, k) - Y(i, k)));
    }
  }
  EXPECT_LT(worst, 1e-5);

  // A strided view (ROI) and a caller workspace give the same result.
  cv::Mat wide(1000, 40, CV_32F, cv::Scalar(9.0f));
  descriptors.copyTo(wide.colRange(2, 38));
  cv::Mat again;
  learning::PredictWorkspace ws;
  mlp.predict(wide.colRange(2, 38), again, ws);
  EXPECT_EQ(cv::norm(again, memberships, cv::NORM_INF), 0.0);

  EXPECT_THROW_WITH(common::InvalidInput, mlp.predict(cv::Mat(5, 35, CV_32F), memberships),
                    "5 x 35");
  EXPECT_THROW_WITH(common::InvalidInput, mlp.predict(cv::Mat(5, 36, CV_64F), memberships),
                    "CV_32FC1");
  mlp.predict(cv::Mat(0, 36, CV_32F), memberships);
  EXPECT_EQ(memberships.rows, 0);
}

// --- Derivatives ------------------------------------------------------------------------------

TEST(Mlp, GradientMatchesFiniteDifferencesAndJtr) {
  learning::Mlp mlp = initializedMlp({5, 6, 4, 3}, 5);
  const Eigen::MatrixXd X = randomMatrix(9, 5, 21, 1.5);
  const Eigen::MatrixXd T = randomOneHot(9, 3, 22);
  Eigen::VectorXd grad;
  const double error = mlp.gradient(X, T, grad);
  EXPECT_NEAR(error, mlp.sumSquaredError(X, T), 1e-14);
  const Eigen::VectorXd w = mlp.weights();
  Eigen::VectorXd fd(w.size());
  const double h = 1e-5;
  for (int i = 0; i < w.size(); ++i) {
    Eigen::VectorXd wp = w, wm = w;
    wp[i] += h;
    wm[i] -= h;
    mlp.setWeights(wp);
    const double ep = mlp.sumSquaredError(X, T);
    mlp.setWeights(wm);
    const double em = mlp.sumSquaredError(X, T);
    fd[i] = (ep - em) / (2 * h);
  }
  mlp.setWeights(w);
  EXPECT_LT((grad - fd).norm() / grad.norm(), 1e-6);

  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  mlp.jacobian(X, T, J, r);
  EXPECT_LT((J.transpose() * r - grad).norm() / grad.norm(), 1e-12);
}

TEST(Mlp, JacobianMatchesFiniteDifferences) {
  for (const std::vector<int>& sizes :
       {std::vector<int>{5, 6, 4, 3}, std::vector<int>{36, 40, 20, 3}, std::vector<int>{3, 2}}) {
    learning::Mlp mlp = initializedMlp(sizes, 9);
    const int K = sizes.back();
    const Eigen::MatrixXd X = randomMatrix(4, sizes.front(), 31, 1.5);
    const Eigen::MatrixXd T = randomOneHot(4, K, 32);
    Eigen::MatrixXd J;
    Eigen::VectorXd r;
    mlp.jacobian(X, T, J, r);
    ASSERT_EQ(J.rows(), 4 * K);
    ASSERT_EQ(J.cols(), mlp.numWeights());
    const Eigen::MatrixXd Y = mlp.forward(X);
    for (int n = 0; n < 4; ++n) {
      for (int k = 0; k < K; ++k) EXPECT_NEAR(r[n * K + k], Y(n, k) - T(n, k), 1e-15);
    }
    const Eigen::VectorXd w = mlp.weights();
    Eigen::MatrixXd fd(J.rows(), J.cols());
    const double h = 1e-5;
    for (int i = 0; i < w.size(); ++i) {
      Eigen::VectorXd wp = w, wm = w;
      wp[i] += h;
      wm[i] -= h;
      mlp.setWeights(wp);
      Eigen::MatrixXd Yp = mlp.forward(X).transpose();  // K x N: column-major = sample-major
      mlp.setWeights(wm);
      Eigen::MatrixXd Ym = mlp.forward(X).transpose();
      fd.col(i) = Eigen::Map<Eigen::VectorXd>(Yp.data(), Yp.size()) -
                  Eigen::Map<Eigen::VectorXd>(Ym.data(), Ym.size());
      fd.col(i) /= 2 * h;
    }
    mlp.setWeights(w);
    EXPECT_LT((J - fd).norm() / J.norm(), 1e-6) << "shape with " << sizes.size() << " layers";
  }
}

TEST(LevenbergMarquardt, ChunkedNormalEquationsEqualFullJacobian) {
  const learning::Mlp mlp = initializedMlp({6, 7, 5, 3}, 4);
  const Eigen::MatrixXd X = randomMatrix(50, 6, 41, 1.5);
  const Eigen::MatrixXd T = randomOneHot(50, 3, 42);
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  mlp.jacobian(X, T, J, r);
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  for (const int variant : {0, 1, 2, 3}) {
    const bool use_float = variant & 1;
    LevenbergMarquardtParams p;
    p.chunk_samples = 7;  // 50 = 7 * 7 + 1: uneven last chunk
    p.float_accumulation = use_float;
    p.factored = variant & 2;
    SCOPED_TRACE(variant);
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
    const double error = LevenbergMarquardtTrainer::normalEquations(mlp, X, T, p, H, g);
    EXPECT_NEAR(error, 0.5 * r.squaredNorm(), 1e-12);
    EXPECT_LT((g - J.transpose() * r).norm() / g.norm(), 1e-13);
    const Eigen::MatrixXd lower = H.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd expected = JtJ.triangularView<Eigen::Lower>();
    EXPECT_LT((lower - expected).norm() / expected.norm(), use_float ? 1e-6 : 1e-13);
  }
}

// --- RPROP sign rules -------------------------------------------------------------------------

TEST(Rprop, SignRules) {
  RpropParams p;
  p.eta_plus = 1.5;
  p.eta_minus = 0.25;
  p.delta_initial = 0.1;
  p.delta_min = 0.01;
  p.delta_max = 0.2;
  RpropState s = RpropState::initial(4, p);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(4);

  // First step: no previous gradient, so every step keeps delta_initial; zero gradient: no move.
  RpropTrainer::step(p, s, Eigen::Vector4d(1, -1, 0, 2), 10.0, w);
  EXPECT_TRUE(w.isApprox(Eigen::Vector4d(-0.1, 0.1, 0, -0.1)));
  EXPECT_TRUE(s.delta.isApprox(Eigen::Vector4d::Constant(0.1)));

  // Same sign grows (capped at delta_max), zero product keeps the step, sign change shrinks and,
  // since the error fell, does not backtrack.
  RpropTrainer::step(p, s, Eigen::Vector4d(2, -3, 1, -1), 9.0, w);
  EXPECT_NEAR(s.delta[0], 0.15, 1e-15);
  EXPECT_NEAR(s.delta[1], 0.15, 1e-15);
  EXPECT_NEAR(s.delta[2], 0.1, 1e-15);
  EXPECT_NEAR(s.delta[3], 0.025, 1e-15);
  EXPECT_NEAR(w[0], -0.25, 1e-15);
  EXPECT_NEAR(w[1], 0.25, 1e-15);
  EXPECT_NEAR(w[2], -0.1, 1e-15);
  EXPECT_NEAR(w[3], -0.1, 1e-15);  // no move after a sign change
  EXPECT_EQ(s.prev_grad[3], 0.0);

  // Growth is capped at delta_max; after the sign change (prev_grad = 0) the step is not adapted.
  RpropTrainer::step(p, s, Eigen::Vector4d(1, -1, 1, -1), 8.0, w);
  EXPECT_NEAR(s.delta[0], 0.2, 1e-15);
  EXPECT_NEAR(s.delta[2], 0.15, 1e-15);
  EXPECT_NEAR(s.delta[3], 0.025, 1e-15);
  EXPECT_NEAR(w[0], -0.45, 1e-15);
  EXPECT_NEAR(w[3], -0.075, 1e-15);

  // Sign change with an increased error: weight backtracking undoes the previous step.
  RpropTrainer::step(p, s, Eigen::Vector4d(-1, -1, 1, -1), 8.5, w);
  EXPECT_NEAR(s.delta[0], 0.05, 1e-15);
  EXPECT_NEAR(w[0], -0.25, 1e-15);  // the -0.2 of the previous step undone
  EXPECT_NEAR(w[2], -0.1 - 0.15 - 0.2, 1e-15);

  // Shrinking is floored at delta_min.
  RpropState f = RpropState::initial(1, p);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(1);
  for (int i = 0; i < 12; ++i) {
    RpropTrainer::step(p, f, Eigen::VectorXd::Constant(1, i % 2 ? 1.0 : -1.0), 1.0, v);
    RpropTrainer::step(p, f, Eigen::VectorXd::Constant(1, i % 2 ? 1.0 : -1.0), 1.0, v);
  }
  EXPECT_GE(f.delta[0], p.delta_min);
  EXPECT_NEAR(f.delta[0], p.delta_min, 1e-15);

  EXPECT_THROW_WITH(common::InvalidInput,
                    RpropTrainer::step(p, s, Eigen::VectorXd::Zero(3), 1.0, w), "3");
}

// --- Parameters -------------------------------------------------------------------------------

TEST(Training, RefusesBadParameters) {
  RpropParams rp;
  rp.eta_plus = 0.9;
  EXPECT_THROW_WITH(common::InvalidParameter, rp.validate(),
                    "RpropParams.eta_plus = 0.9: must be > 1");
  rp = RpropParams{};
  rp.eta_minus = 1.0;
  EXPECT_THROW_WITH(common::InvalidParameter, RpropTrainer(rp, {}), "RpropParams.eta_minus = 1");
  rp = RpropParams{};
  rp.delta_min = 0;
  EXPECT_THROW_WITH(common::InvalidParameter, rp.validate(), "RpropParams.delta_min = 0");

  LevenbergMarquardtParams lp;
  lp.mu_increase = 1.0;
  EXPECT_THROW_WITH(common::InvalidParameter, lp.validate(),
                    "LevenbergMarquardtParams.mu_increase = 1");
  lp = LevenbergMarquardtParams{};
  lp.mu_decrease = 2;
  EXPECT_THROW_WITH(common::InvalidParameter, LevenbergMarquardtTrainer(lp, {}), "mu_decrease = 2");
  lp = LevenbergMarquardtParams{};
  lp.max_trials_per_epoch = 0;
  EXPECT_THROW_WITH(common::InvalidParameter, lp.validate(), "max_trials_per_epoch = 0");
  lp = LevenbergMarquardtParams{};
  lp.chunk_samples = 0;
  EXPECT_THROW_WITH(common::InvalidParameter, lp.validate(), "chunk_samples = 0");

  TrainingOptions o;
  o.validation_fraction = 1.0;
  EXPECT_THROW_WITH(common::InvalidParameter, o.validate(),
                    "TrainingOptions.validation_fraction = 1");
  o = TrainingOptions{};
  o.max_epochs = 0;
  EXPECT_THROW_WITH(common::InvalidParameter, RpropTrainer({}, o),
                    "TrainingOptions.max_epochs = 0");
  o = TrainingOptions{};
  o.patience = -1;
  EXPECT_THROW_WITH(common::InvalidParameter, o.validate(), "TrainingOptions.patience = -1");
}

TEST(Training, RefusesWrongInputSizes) {
  learning::Mlp mlp({4, 3, 2});
  const RpropTrainer rprop;
  const LevenbergMarquardtTrainer lm;
  EXPECT_THROW_WITH(common::InvalidInput,
                    rprop.train(mlp, Eigen::MatrixXd::Zero(10, 5), Eigen::MatrixXd::Zero(10, 2)),
                    "10 x 5");
  EXPECT_THROW_WITH(common::InvalidInput,
                    lm.train(mlp, Eigen::MatrixXd::Zero(10, 4), Eigen::MatrixXd::Zero(9, 2)),
                    "9 x 2, need 10 x 2");
  EXPECT_THROW_WITH(common::InvalidInput,
                    lm.train(mlp, Eigen::MatrixXd::Zero(10, 4), Eigen::MatrixXd::Zero(10, 3)),
                    "10 x 3");
}

// --- Split and early stopping -----------------------------------------------------------------

TEST(Training, SplitIsDeterministicAndDisjoint) {
  const TrainValidationSplit a = splitTrainValidation(100, 0.15, 3);
  const TrainValidationSplit b = splitTrainValidation(100, 0.15, 3);
  const TrainValidationSplit c = splitTrainValidation(100, 0.15, 4);
  EXPECT_EQ(a.validation, b.validation);
  EXPECT_NE(a.validation, c.validation);
  ASSERT_EQ(a.validation.size(), 15u);
  ASSERT_EQ(a.train.size(), 85u);
  std::vector<int> all(a.train);
  all.insert(all.end(), a.validation.begin(), a.validation.end());
  std::sort(all.begin(), all.end());
  for (int i = 0; i < 100; ++i) EXPECT_EQ(all[i], i);
  EXPECT_EQ(splitTrainValidation(1, 0.5, 1).train.size(), 1u);  // >= 1 stays for training
  EXPECT_TRUE(splitTrainValidation(10, 0.0, 1).validation.empty());
}

TEST(Training, EarlyStoppingRule) {
  EarlyStopping s(2);
  const Eigen::VectorXd w1 = Eigen::VectorXd::Constant(2, 1.0);
  EXPECT_TRUE(s.update(0, 5.0, w1));
  EXPECT_TRUE(s.update(1, 4.0, 2 * w1));
  EXPECT_FALSE(s.update(2, 4.0, 3 * w1));  // a tie is no improvement
  EXPECT_FALSE(s.shouldStop());
  EXPECT_FALSE(s.update(3, 4.5, 4 * w1));
  EXPECT_TRUE(s.shouldStop());
  EXPECT_EQ(s.bestEpoch(), 1);
  EXPECT_EQ(s.bestError(), 4.0);
  EXPECT_EQ(s.bestWeights(), 2 * w1);
  EarlyStopping never(0);
  never.update(0, 1.0, w1);
  for (int i = 1; i < 50; ++i) never.update(i, 2.0, w1);
  EXPECT_FALSE(never.shouldStop());
}

TEST(Training, EarlyStoppingRestoresBestValidationWeights) {
  // Noisy labels and a large net: LM overfits quickly, so validation error rises.
  const Eigen::MatrixXd X = randomMatrix(120, 4, 51);
  Eigen::MatrixXd T = randomOneHot(120, 2, 52);
  TrainingOptions o;
  o.validation_fraction = 0.3;
  o.max_epochs = 200;
  o.patience = 4;
  o.seed = 5;
  learning::Mlp mlp({4, 12, 2});
  int calls = 0;
  const TrainingReport report =
      LevenbergMarquardtTrainer({}, o).train(mlp, X, T, [&](const EpochRecord& r) {
        ++calls;
        EXPECT_EQ(r.epoch, calls);
      });
  EXPECT_EQ(calls, static_cast<int>(report.epochs.size()));
  ASSERT_LT(report.best_epoch, static_cast<int>(report.epochs.size()));
  EXPECT_NE(report.stop_reason.find("validation error did not improve for 4 epochs"),
            std::string::npos)
      << report.stop_reason;
  // The model holds the weights of the best epoch: its validation mse is the reported best.
  const TrainValidationSplit split = splitTrainValidation(120, 0.3, 5);
  Eigen::MatrixXd Xv(split.validation.size(), 4), Tv(split.validation.size(), 2);
  for (size_t i = 0; i < split.validation.size(); ++i) {
    Xv.row(i) = X.row(split.validation[i]);
    Tv.row(i) = T.row(split.validation[i]);
  }
  const double mse = 2.0 * mlp.sumSquaredError(mlp.standardize(Xv), Tv) / Tv.size();
  EXPECT_DOUBLE_EQ(mse, report.best_validation_mse);
  if (report.best_epoch > 0) {
    EXPECT_DOUBLE_EQ(report.epochs[report.best_epoch - 1].validation_mse, mse);
  }
}

// --- Learning ---------------------------------------------------------------------------------

TEST(Training, XorWithBothTrainers) {
  Eigen::MatrixXd X, T;
  xorData(X, T);
  TrainingOptions o;
  o.validation_fraction = 0.0;
  o.patience = 0;
  o.target_mse = 1e-3;
  for (const bool use_lm : {true, false}) {
    o.max_epochs = use_lm ? 200 : 2000;
    learning::Mlp mlp({2, 4, 1});
    const TrainingReport report = use_lm ? LevenbergMarquardtTrainer({}, o).train(mlp, X, T)
                                         : RpropTrainer({}, o).train(mlp, X, T);
    const Eigen::MatrixXd Y = mlp.forward(mlp.standardize(X));
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(Y(i, 0) > 0.5, T(i, 0) > 0.5) << (use_lm ? "LM" : "RPROP");
    EXPECT_LT((Y - T).squaredNorm() / 4, 2e-3) << (use_lm ? "LM " : "RPROP ") << report.stop_reason;
  }
}

TEST(Training, TwoSpiralsWithBothTrainers) {
  Eigen::MatrixXd X, T;
  twoSpirals(X, T);
  TrainingOptions o;
  o.validation_fraction = 0.0;
  o.patience = 0;
  o.target_mse = 0.005;
  o.seed = 2;
  for (const bool use_lm : {true, false}) {
    o.max_epochs = use_lm ? 300 : 20000;
    learning::Mlp mlp({2, 16, 16, 1});
    const auto t0 = std::chrono::steady_clock::now();
    const TrainingReport report = use_lm ? LevenbergMarquardtTrainer({}, o).train(mlp, X, T)
                                         : RpropTrainer({}, o).train(mlp, X, T);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double accuracy = accuracyOneOutput(mlp, X, T);
    EXPECT_GE(accuracy, 0.95) << (use_lm ? "LM " : "RPROP ") << report.stop_reason << " after "
                              << report.epochs.size() << " epochs";
    RecordProperty(use_lm ? "lm_epochs" : "rprop_epochs", static_cast<int>(report.epochs.size()));
    std::printf("two spirals %s: %zu epochs, %.3f s, train mse %.4g, accuracy %.3f\n",
                use_lm ? "LM" : "RPROP", report.epochs.size(), seconds,
                report.epochs.back().train_mse, accuracy);
  }
}

TEST(Training, SameSeedSameModelDifferentSeedDifferent) {
  const Eigen::MatrixXd X = randomMatrix(150, 5, 61);
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(150, 3);
  for (int i = 0; i < 150; ++i)
    T(i, X(i, 0) + X(i, 1) * X(i, 2) > 0 ? 0 : (X(i, 3) > 0 ? 1 : 2)) = 1;
  TrainingOptions o;
  o.max_epochs = 15;
  for (const bool use_lm : {true, false}) {
    auto run = [&](std::uint32_t seed) {
      o.seed = seed;
      learning::Mlp mlp({5, 8, 6, 3});
      if (use_lm) {
        LevenbergMarquardtTrainer({}, o).train(mlp, X, T);
      } else {
        RpropTrainer({}, o).train(mlp, X, T);
      }
      return mlp;
    };
    const learning::Mlp a = run(3), b = run(3), c = run(4);
    EXPECT_EQ(a.weights(), b.weights());
    EXPECT_EQ(a.inputMean(), b.inputMean());
    EXPECT_NE(a.weights(), c.weights());
  }
}

TEST(Training, ContinuesFromCallerWeights) {
  Eigen::MatrixXd X, T;
  xorData(X, T);
  TrainingOptions o;
  o.validation_fraction = 0.0;
  o.max_epochs = 1;
  learning::Mlp mlp({2, 4, 1});
  mlp.initialize(99);
  const Eigen::VectorXd w0 = mlp.weights();
  RpropTrainer({}, o).train(mlp, X, T);
  // One RPROP step from w0: every weight with a non-zero gradient moved by delta_initial.
  const Eigen::VectorXd moved = (mlp.weights() - w0).cwiseAbs();
  for (int i = 0; i < moved.size(); ++i) {
    EXPECT_TRUE(moved[i] == 0.0 || std::abs(moved[i] - 0.1) < 1e-12) << moved[i];
  }
}

}  // namespace
}  // namespace ir_terrain::offline::training
