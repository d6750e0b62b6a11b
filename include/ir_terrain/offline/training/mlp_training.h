// What the MLP trainers (RpropTrainer, LevenbergMarquardtTrainer) share: options, the per-epoch
// record and final report, the deterministic train/validation split, early stopping, and the
// epoch loop that ties them together.
//
// Every trainer's train(mlp, X_raw, T, callback):
//   1. checks sizes (InvalidInput naming them) and options (InvalidParameter naming the field);
//   2. splits round(validation_fraction * N) samples, chosen by a seeded Fisher-Yates shuffle,
//      off as the validation set (at least one sample stays for training);
//   3. fits the model's standardisation on the training part (always, replacing any earlier one);
//   4. initialises the weights with mlp.initialize(seed) unless mlp.isInitialized() (the caller
//      called initialize() or setWeights(), or trained it before: training then continues from
//      the current weights);
//   5. runs epochs, calling the callback after each, until max_epochs, target_mse, early stopping
//      or a trainer-specific stop (e.g. LM's mu_max);
//   6. leaves the weights of the best epoch (lowest validation mse; lowest training mse when
//      there is no validation set) in the model.
// Everything runs on the calling thread; the same data, options and seed give the same model
// bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ir_terrain/learning/mlp.h"

namespace ir_terrain::offline::training {

struct TrainingOptions {
  /// Fraction of the samples held out for validation, in [0, 1). 0: no validation set.
  double validation_fraction = 0.15;
  /// Maximum number of epochs (full passes over the training set), >= 1.
  int max_epochs = 100;
  /// Early stopping: stop when the monitored error (validation mse, or training mse without a
  /// validation set) has not improved for `patience` epochs; 0 disables early stopping (the
  /// best weights are still restored). Default as MATLAB's max_fail.
  int patience = 6;
  /// Seed of the validation split and of the weight initialisation.
  std::uint32_t seed = 1;
  /// Stop as soon as the training mse is <= target_mse (>= 0; 0 never triggers in practice).
  double target_mse = 0.0;

  /// Throws InvalidParameter naming the field, e.g. "TrainingOptions.max_epochs = 0: must be >= 1".
  void validate() const;
};

/// mse = mean over samples and outputs of (y - t)^2 (= 2 E / (N K)).
struct EpochRecord {
  int epoch = 0;                // 1-based
  double train_mse = 0.0;       // after this epoch's update
  double validation_mse = 0.0;  // NaN without a validation set
  double seconds = 0.0;         // wall time of this epoch (update and both evaluations)
};

struct TrainingReport {
  std::vector<EpochRecord> epochs;
  int best_epoch = 0;                // 0: the initial weights were best
  double best_validation_mse = 0.0;  // monitored mse at best_epoch (training mse if no validation)
  double seconds = 0.0;              // whole train() call
  std::string stop_reason;           // e.g. "max_epochs reached", "target_mse reached"
};

/// Called after every epoch, e.g. for a progress bar.
using EpochCallback = std::function<void(const EpochRecord&)>;

/// Sample indices of a deterministic split.
struct TrainValidationSplit {
  std::vector<int> train, validation;  // each in increasing order
};
/// Shuffles 0..n-1 with a Fisher-Yates shuffle driven by raw std::mt19937 output (portable) and
/// takes the first round(fraction * n) as validation, keeping >= 1 for training. Throws
/// InvalidParameter for n < 1 or fraction outside [0, 1).
TrainValidationSplit splitTrainValidation(int n, double validation_fraction, std::uint32_t seed);

/// Tracks the best error and its weights; stop when no improvement for `patience` updates.
class EarlyStopping {
 public:
  /// patience 0 never stops.
  explicit EarlyStopping(int patience) : patience_(patience) {}
  /// Records the error of an epoch; returns true (and copies the weights) if it is a new best.
  /// Ties do not count as improvement.
  bool update(int epoch, double error, const Eigen::VectorXd& weights);
  bool shouldStop() const { return patience_ > 0 && epochs_since_best_ >= patience_; }
  int bestEpoch() const { return best_epoch_; }
  double bestError() const { return best_error_; }
  const Eigen::VectorXd& bestWeights() const { return best_weights_; }

 private:
  int patience_;
  int best_epoch_ = -1;
  int epochs_since_best_ = 0;
  double best_error_ = 0.0;
  Eigen::VectorXd best_weights_;
};

/// What one epoch of an optimiser reports to the epoch loop.
struct EpochOutcome {
  /// E = 1/2 sum (y - t)^2 on the training set at the weights left in the model; NaN if the
  /// optimiser did not compute it (the loop then does).
  double train_sse = std::numeric_limits<double>::quiet_NaN();
  /// Non-empty: stop training after this epoch, with this reason.
  std::string stop_reason;
};
/// One epoch of an optimiser: updates mlp's weights using the standardised training set.
using EpochStep = std::function<EpochOutcome(learning::Mlp& mlp, const Eigen::MatrixXd& X_std,
                                             const Eigen::MatrixXd& T)>;

/// The shared train() procedure described in the file comment, with `step` as the optimiser.
TrainingReport runTraining(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw,
                           const Eigen::MatrixXd& T, const TrainingOptions& options,
                           const EpochCallback& callback, const EpochStep& step);

}  // namespace ir_terrain::offline::training
