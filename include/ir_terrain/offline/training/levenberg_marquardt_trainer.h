// Levenberg-Marquardt training of the MLP on the sum-of-squares error E = 1/2 |r|^2, r = y - t.
// Each epoch computes, over the whole training set, the Gauss-Newton matrix H = J^T J and the
// gradient g = J^T r (J = dr/dw, N*K x numWeights), accumulated in chunks of samples so that J is
// never held whole (40,000 x 3 rows x 2,363 columns would be 2.3 GB). Then, up to
// max_trials_per_epoch times: solve (H + mu I) dw = -g by Cholesky (Eigen::LLT); if
// E(w + dw) < E(w) accept the step and set mu = max(mu * mu_decrease, mu_min), else set
// mu = mu * mu_increase and retry. When no trial is accepted, the weights stay unchanged and the
// next epoch reuses H and g. Training stops when mu exceeds mu_max.
//
// Cost: J^T J from J's rows is N * K * P^2 / 2 multiply-adds per epoch (P = numWeights()),
// 3.4e11 for 40,000 samples of the 36-40-20-3 net, and dominates the epoch. By default
// (`factored`) H is instead computed exactly from the per-layer Kronecker structure of J
// (Mlp::jacobianFactors): block (l, l2) of H is sum_n (D_l^T D_l2)_n (x) (a_l a_l2^T)_n, one
// GEMM per layer pair over the samples, K times fewer multiply-adds. With float_accumulation
// (default) those GEMMs run in single precision (about twice as fast with SSE) on each chunk and
// are summed into double; g, E and the Cholesky solve are always double.
#pragma once

#include <Eigen/Core>

#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/offline/training/mlp_training.h"

namespace ir_terrain::offline::training {

struct LevenbergMarquardtParams {
  double mu_initial = 1e-2;       // in [mu_min, mu_max]
  double mu_increase = 10.0;      // > 1
  double mu_decrease = 0.1;       // in (0, 1)
  double mu_max = 1e10;           // > mu_min
  double mu_min = 1e-12;          // >= 0
  int max_trials_per_epoch = 10;  // >= 1
  /// Samples per chunk of the Jacobian (chunk_samples * K rows of J), >= 1.
  int chunk_samples = 512;
  /// H from the Kronecker factors of J (exact, K times fewer flops); false: rank updates of
  /// explicit J chunks (the reference).
  bool factored = true;
  /// Form each chunk's contribution to H in float (summed in double); false: all double.
  bool float_accumulation = true;
  /// Throws InvalidParameter naming the field, e.g. "LevenbergMarquardtParams.mu_increase = 1:
  /// must be > 1".
  void validate() const;
};

class LevenbergMarquardtTrainer {
 public:
  /// Both are validated here (InvalidParameter).
  LevenbergMarquardtTrainer(LevenbergMarquardtParams params = {}, TrainingOptions options = {});

  /// Trains with the shared procedure of mlp_training.h; one epoch = one H, g and up to
  /// max_trials_per_epoch solves. The stop reason "mu exceeded mu_max" ends training early.
  TrainingReport train(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw, const Eigen::MatrixXd& T,
                       const EpochCallback& callback = {}) const;

  /// H = J^T J (only the lower triangle is written; the upper is left as is), g = J^T r over
  /// standardised inputs, chunk by chunk; returns E = 1/2 |r|^2.
  static double normalEquations(const learning::Mlp& mlp, const Eigen::MatrixXd& X_std,
                                const Eigen::MatrixXd& T, const LevenbergMarquardtParams& params,
                                Eigen::MatrixXd& H, Eigen::VectorXd& g);

  const LevenbergMarquardtParams& params() const { return params_; }
  const TrainingOptions& options() const { return options_; }

 private:
  LevenbergMarquardtParams params_;
  TrainingOptions options_;
};

}  // namespace ir_terrain::offline::training
