// Benchmarks of the MLP: classification of one frame's descriptors and one training epoch of
// each trainer on a synthetic set of the size of the method's training set (40,000 x 36, 3
// classes). Data come from a fixed-seed generator; main() is provided by another file.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/offline/training/levenberg_marquardt_trainer.h"
#include "ir_terrain/offline/training/rprop_trainer.h"

namespace ir_terrain {
namespace learning {
namespace {

/// n descriptors of 36 values in [0, 1) with a class-dependent structure, and one-hot targets.
void syntheticSet(int n, Eigen::MatrixXd& X, Eigen::MatrixXd& T) {
  std::mt19937 rng(12345);
  X.resize(n, 36);
  T = Eigen::MatrixXd::Zero(n, 3);
  for (int i = 0; i < n; ++i) {
    const int c = static_cast<int>(rng() % 3);
    for (int j = 0; j < 36; ++j) {
      const double u = rng() / 4294967296.0;
      X(i, j) = 0.6 * u + 0.4 * (0.5 + 0.5 * std::sin(0.7 * j * (c + 1)));
    }
    T(i, c) = 1.0;
  }
}

void BM_MlpClassify1500(benchmark::State& state) {
  learning::Mlp mlp;
  mlp.initialize(1);
  cv::Mat descriptors(1500, 36, CV_32F), memberships;
  cv::randu(descriptors, 0.0f, 1.0f);
  mlp.predict(descriptors, memberships);  // warm-up: workspace and output allocated
  for (auto _ : state) {
    mlp.predict(descriptors, memberships);
    benchmark::DoNotOptimize(memberships.data);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * 1500);
}
BENCHMARK(BM_MlpClassify1500)->Unit(benchmark::kMicrosecond);

/// Full-batch gradient of the 36-40-20-3 net: the cost of one RPROP epoch.
void BM_MlpGradient(benchmark::State& state) {
  Eigen::MatrixXd X, T;
  syntheticSet(static_cast<int>(state.range(0)), X, T);
  learning::Mlp mlp;
  mlp.initialize(1);
  mlp.fitStandardization(X);
  const Eigen::MatrixXd Xs = mlp.standardize(X);
  Eigen::VectorXd grad;
  for (auto _ : state) benchmark::DoNotOptimize(mlp.gradient(Xs, T, grad));
}
BENCHMARK(BM_MlpGradient)->Arg(40000)->Unit(benchmark::kMillisecond);

/// RPROP training, 20 epochs, no validation; reports seconds per epoch.
void BM_MlpRpropEpoch(benchmark::State& state) {
  Eigen::MatrixXd X, T;
  syntheticSet(static_cast<int>(state.range(0)), X, T);
  offline::training::TrainingOptions options;
  options.validation_fraction = 0.0;
  options.max_epochs = 20;
  options.patience = 0;
  double per_epoch = 0;
  for (auto _ : state) {
    learning::Mlp mlp;
    const offline::training::TrainingReport report =
        offline::training::RpropTrainer({}, options).train(mlp, X, T);
    per_epoch = report.seconds / report.epochs.size();
  }
  state.counters["s_per_epoch"] = per_epoch;
}
BENCHMARK(BM_MlpRpropEpoch)->Arg(40000)->Unit(benchmark::kMillisecond)->Iterations(1);

/// H = J^T J and g = J^T r over the set: the dominant cost of an LM epoch. Arguments: samples,
/// float accumulation, factored (Kronecker) form.
void BM_MlpLmNormalEquations(benchmark::State& state) {
  Eigen::MatrixXd X, T;
  syntheticSet(static_cast<int>(state.range(0)), X, T);
  learning::Mlp mlp;
  mlp.initialize(1);
  mlp.fitStandardization(X);
  const Eigen::MatrixXd Xs = mlp.standardize(X);
  offline::training::LevenbergMarquardtParams params;
  params.float_accumulation = state.range(1) != 0;
  params.factored = state.range(2) != 0;
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        offline::training::LevenbergMarquardtTrainer::normalEquations(mlp, Xs, T, params, H, g));
  }
}
BENCHMARK(BM_MlpLmNormalEquations)
    ->Args({4000, 1, 1})
    ->Args({4000, 0, 1})
    ->Args({4000, 1, 0})
    ->Args({4000, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

/// One whole LM epoch (normal equations and the trials) on the full-size set.
void BM_MlpLmEpoch(benchmark::State& state) {
  Eigen::MatrixXd X, T;
  syntheticSet(static_cast<int>(state.range(0)), X, T);
  offline::training::TrainingOptions options;
  options.validation_fraction = 0.0;
  options.max_epochs = 1;
  options.patience = 0;
  for (auto _ : state) {
    learning::Mlp mlp;
    const offline::training::TrainingReport report =
        offline::training::LevenbergMarquardtTrainer({}, options).train(mlp, X, T);
    state.counters["s_per_epoch"] = report.epochs.front().seconds;
  }
}
BENCHMARK(BM_MlpLmEpoch)->Arg(40000)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace learning
}  // namespace ir_terrain
