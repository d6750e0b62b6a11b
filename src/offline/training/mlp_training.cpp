#include "ir_terrain/offline/training/mlp_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::offline::training {

namespace {

template <typename T>
std::string str(const T& value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

/// Unbiased integer in [0, bound) from raw mt19937 output (rejection of the short last block).
std::uint32_t uniformBelow(std::mt19937& rng, std::uint32_t bound) {
  const std::uint32_t threshold = static_cast<std::uint32_t>(-bound) % bound;
  for (;;) {
    const std::uint32_t x = static_cast<std::uint32_t>(rng());
    if (x >= threshold) return x % bound;
  }
}

Eigen::MatrixXd gatherRows(const Eigen::MatrixXd& M, const std::vector<int>& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), M.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(i) = M.row(rows[i]);
  return out;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

void TrainingOptions::validate() const {
  common::requireParameter(validation_fraction >= 0.0 && validation_fraction < 1.0,
                           "TrainingOptions", "validation_fraction", validation_fraction,
                           "must be in [0, 1)");
  common::requireParameter(max_epochs >= 1, "TrainingOptions", "max_epochs", max_epochs,
                           "must be >= 1");
  common::requireParameter(patience >= 0, "TrainingOptions", "patience", patience,
                           "must be >= 0 (0 disables early stopping)");
  common::requireParameter(target_mse >= 0.0, "TrainingOptions", "target_mse", target_mse,
                           "must be >= 0");
}

TrainValidationSplit splitTrainValidation(int n, double validation_fraction, std::uint32_t seed) {
  if (n < 1)
    common::failParameter("splitTrainValidation: n", common::formatValue(n), "must be >= 1");
  common::requireParameter(validation_fraction >= 0.0 && validation_fraction < 1.0,
                           "TrainingOptions", "validation_fraction", validation_fraction,
                           "must be in [0, 1)");
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  // A stream distinct from Mlp::initialize(seed).
  std::mt19937 rng(seed ^ 0x5bd1e995u);
  for (int i = n - 1; i > 0; --i) {
    std::swap(order[i], order[uniformBelow(rng, static_cast<std::uint32_t>(i) + 1)]);
  }
  const int n_val =
      std::min(n - 1, static_cast<int>(std::lround(validation_fraction * static_cast<double>(n))));
  TrainValidationSplit split;
  split.validation.assign(order.begin(), order.begin() + n_val);
  split.train.assign(order.begin() + n_val, order.end());
  std::sort(split.validation.begin(), split.validation.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

bool EarlyStopping::update(int epoch, double error, const Eigen::VectorXd& weights) {
  if (best_epoch_ < 0 || error < best_error_) {
    best_epoch_ = epoch;
    best_error_ = error;
    best_weights_ = weights;
    epochs_since_best_ = 0;
    return true;
  }
  ++epochs_since_best_;
  return false;
}

TrainingReport runTraining(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw,
                           const Eigen::MatrixXd& T, const TrainingOptions& options,
                           const EpochCallback& callback, const EpochStep& step) {
  const auto t_start = std::chrono::steady_clock::now();
  options.validate();
  if (X_raw.rows() < 1 || X_raw.cols() != mlp.inputSize()) {
    throw common::InvalidInput("training inputs are " + str(X_raw.rows()) + " x " +
                               str(X_raw.cols()) + ", need >= 1 rows and " + str(mlp.inputSize()) +
                               " columns");
  }
  if (T.rows() != X_raw.rows() || T.cols() != mlp.outputSize()) {
    throw common::InvalidInput("training targets are " + str(T.rows()) + " x " + str(T.cols()) +
                               ", need " + str(X_raw.rows()) + " x " + str(mlp.outputSize()));
  }
  if (!X_raw.allFinite() || !T.allFinite()) {
    throw common::InvalidInput("training inputs and targets must be finite");
  }

  const TrainValidationSplit split = splitTrainValidation(
      static_cast<int>(X_raw.rows()), options.validation_fraction, options.seed);
  const Eigen::MatrixXd X_train_raw = gatherRows(X_raw, split.train);
  mlp.fitStandardization(X_train_raw);
  if (!mlp.isInitialized()) mlp.initialize(options.seed);
  const Eigen::MatrixXd X_train = mlp.standardize(X_train_raw);
  const Eigen::MatrixXd T_train = gatherRows(T, split.train);
  const Eigen::MatrixXd X_val = mlp.standardize(gatherRows(X_raw, split.validation));
  const Eigen::MatrixXd T_val = gatherRows(T, split.validation);
  const bool has_val = !split.validation.empty();
  const int K = mlp.outputSize();
  const double train_norm = 2.0 / (static_cast<double>(X_train.rows()) * K);
  const double val_norm = has_val ? 2.0 / (static_cast<double>(X_val.rows()) * K) : 0.0;
  auto validationMse = [&] {
    return has_val ? val_norm * mlp.sumSquaredError(X_val, T_val)
                   : std::numeric_limits<double>::quiet_NaN();
  };

  EarlyStopping stopping(options.patience);
  stopping.update(0, has_val ? validationMse() : train_norm * mlp.sumSquaredError(X_train, T_train),
                  mlp.weights());

  TrainingReport report;
  report.stop_reason = "max_epochs reached";
  for (int epoch = 1; epoch <= options.max_epochs; ++epoch) {
    const auto t_epoch = std::chrono::steady_clock::now();
    const EpochOutcome outcome = step(mlp, X_train, T_train);
    EpochRecord record;
    record.epoch = epoch;
    record.train_mse =
        train_norm *
        (std::isnan(outcome.train_sse) ? mlp.sumSquaredError(X_train, T_train) : outcome.train_sse);
    record.validation_mse = validationMse();
    record.seconds = seconds(t_epoch);
    report.epochs.push_back(record);
    if (callback) callback(record);

    stopping.update(epoch, has_val ? record.validation_mse : record.train_mse, mlp.weights());
    if (record.train_mse <= options.target_mse) {
      report.stop_reason = "target_mse reached";
      break;
    }
    if (!outcome.stop_reason.empty()) {
      report.stop_reason = outcome.stop_reason;
      break;
    }
    if (stopping.shouldStop()) {
      report.stop_reason = std::string(has_val ? "validation" : "training") +
                           " error did not improve for " + str(options.patience) + " epochs";
      break;
    }
  }
  mlp.setWeights(stopping.bestWeights());
  report.best_epoch = stopping.bestEpoch();
  report.best_validation_mse = stopping.bestError();
  report.seconds = seconds(t_start);
  return report;
}

}  // namespace ir_terrain::offline::training
