// Full-batch iRPROP+ (Igel & Huesken 2000, "Improving the Rprop learning algorithm") for the MLP.
// Each weight has its own step size, adapted from the signs of successive gradients only:
//   g_prev * g > 0: delta = min(delta * eta_plus, delta_max), w -= sign(g) * delta
//   g_prev * g < 0: delta = max(delta * eta_minus, delta_min); if the error increased since the
//                   previous step, undo the previous weight change; then g := 0 (no step now, and
//                   no adaptation at the next step)
//   g_prev * g = 0: delta unchanged, w -= sign(g) * delta
#pragma once

#include <limits>

#include <Eigen/Core>

#include "ir_terrain/learning/mlp.h"
#include "ir_terrain/offline/training/mlp_training.h"

namespace ir_terrain::offline::training {

struct RpropParams {
  double eta_plus = 1.2;       // > 1
  double eta_minus = 0.5;      // in (0, 1)
  double delta_initial = 0.1;  // in [delta_min, delta_max]
  double delta_min = 1e-6;     // > 0
  double delta_max = 50.0;     // >= delta_min
  /// Throws InvalidParameter naming the field, e.g. "RpropParams.eta_plus = 0.9: must be > 1".
  void validate() const;
};

/// Per-weight state of iRPROP+.
struct RpropState {
  Eigen::VectorXd delta;      // current step sizes
  Eigen::VectorXd prev_grad;  // gradient of the previous step (0 after a sign change)
  Eigen::VectorXd prev_step;  // weight change of the previous step
  double prev_error = std::numeric_limits<double>::infinity();

  /// Fresh state for n weights: delta = delta_initial, no previous gradient or step.
  static RpropState initial(int n, const RpropParams& params);
};

class RpropTrainer {
 public:
  /// Both are validated here (InvalidParameter).
  RpropTrainer(RpropParams params = {}, TrainingOptions options = {});

  /// Trains with the shared procedure of mlp_training.h; one epoch = one full-batch gradient
  /// and one iRPROP+ update.
  TrainingReport train(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw, const Eigen::MatrixXd& T,
                       const EpochCallback& callback = {}) const;

  /// One iRPROP+ update of `weights` given the gradient and error E at those weights. Throws
  /// InvalidInput if the sizes of grad, weights and state differ.
  static void step(const RpropParams& params, RpropState& state, const Eigen::VectorXd& grad,
                   double error, Eigen::VectorXd& weights);

  const RpropParams& params() const { return params_; }
  const TrainingOptions& options() const { return options_; }

 private:
  RpropParams params_;
  TrainingOptions options_;
};

}  // namespace ir_terrain::offline::training
