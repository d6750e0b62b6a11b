#include "ir_terrain/offline/training/rprop_trainer.h"

#include <algorithm>
#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::offline::training {

void RpropParams::validate() const {
  const auto require = [](bool ok, const char* field, double value, const char* rule) {
    common::requireParameter(ok, "RpropParams", field, value, rule);
  };
  require(eta_plus > 1.0, "eta_plus", eta_plus, "must be > 1");
  require(eta_minus > 0.0 && eta_minus < 1.0, "eta_minus", eta_minus, "must be in (0, 1)");
  require(delta_min > 0.0, "delta_min", delta_min, "must be > 0");
  require(delta_max >= delta_min, "delta_max", delta_max, "must be >= delta_min");
  require(delta_initial >= delta_min && delta_initial <= delta_max, "delta_initial", delta_initial,
          "must be in [delta_min, delta_max]");
}

RpropState RpropState::initial(int n, const RpropParams& params) {
  RpropState s;
  s.delta = Eigen::VectorXd::Constant(n, params.delta_initial);
  s.prev_grad = Eigen::VectorXd::Zero(n);
  s.prev_step = Eigen::VectorXd::Zero(n);
  return s;
}

RpropTrainer::RpropTrainer(RpropParams params, TrainingOptions options)
    : params_(params), options_(options) {
  params_.validate();
  options_.validate();
}

void RpropTrainer::step(const RpropParams& p, RpropState& s, const Eigen::VectorXd& grad,
                        double error, Eigen::VectorXd& weights) {
  const Eigen::Index n = weights.size();
  if (grad.size() != n || s.delta.size() != n || s.prev_grad.size() != n ||
      s.prev_step.size() != n) {
    throw common::InvalidInput("RpropTrainer::step: gradient has " + std::to_string(grad.size()) +
                               " entries, weights " + std::to_string(n) + ", state " +
                               std::to_string(s.delta.size()));
  }
  const bool error_increased = error > s.prev_error;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double g = grad[i];
    const double product = s.prev_grad[i] * g;
    if (product > 0.0) {
      s.delta[i] = std::min(s.delta[i] * p.eta_plus, p.delta_max);
    } else if (product < 0.0) {
      s.delta[i] = std::max(s.delta[i] * p.eta_minus, p.delta_min);
      if (error_increased) {
        weights[i] -= s.prev_step[i];
        s.prev_step[i] = -s.prev_step[i];
      } else {
        s.prev_step[i] = 0.0;
      }
      s.prev_grad[i] = 0.0;
      continue;
    }
    const double dw = g > 0.0 ? -s.delta[i] : (g < 0.0 ? s.delta[i] : 0.0);
    weights[i] += dw;
    s.prev_step[i] = dw;
    s.prev_grad[i] = g;
  }
  s.prev_error = error;
}

TrainingReport RpropTrainer::train(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw,
                                   const Eigen::MatrixXd& T, const EpochCallback& callback) const {
  RpropState state = RpropState::initial(mlp.numWeights(), params_);
  Eigen::VectorXd grad, w;
  const RpropParams& params = params_;
  const EpochStep epoch = [&](learning::Mlp& m, const Eigen::MatrixXd& X,
                              const Eigen::MatrixXd& Tt) {
    const double error = m.gradient(X, Tt, grad);
    w = m.weights();
    step(params, state, grad, error, w);
    m.setWeights(w);
    return EpochOutcome{};
  };
  return runTraining(mlp, X_raw, T, options_, callback, epoch);
}

}  // namespace ir_terrain::offline::training
