#include "ir_terrain/offline/training/levenberg_marquardt_trainer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::offline::training {

void LevenbergMarquardtParams::validate() const {
  const auto require = [](bool ok, const char* field, double value, const char* rule) {
    common::requireParameter(ok, "LevenbergMarquardtParams", field, value, rule);
  };
  require(mu_min >= 0.0, "mu_min", mu_min, "must be >= 0");
  require(mu_max > mu_min && std::isfinite(mu_max), "mu_max", mu_max,
          "must be finite and > mu_min");
  require(mu_initial >= mu_min && mu_initial <= mu_max && mu_initial > 0.0, "mu_initial",
          mu_initial, "must be > 0 and in [mu_min, mu_max]");
  require(mu_increase > 1.0, "mu_increase", mu_increase, "must be > 1");
  require(mu_decrease > 0.0 && mu_decrease < 1.0, "mu_decrease", mu_decrease, "must be in (0, 1)");
  require(max_trials_per_epoch >= 1, "max_trials_per_epoch", max_trials_per_epoch, "must be >= 1");
  require(chunk_samples >= 1, "chunk_samples", chunk_samples, "must be >= 1");
}

LevenbergMarquardtTrainer::LevenbergMarquardtTrainer(LevenbergMarquardtParams params,
                                                     TrainingOptions options)
    : params_(params), options_(options) {
  params_.validate();
  options_.validate();
}

namespace {

/// H = J^T J from the Jacobian factors (see Mlp::jacobianFactors). For weight layers l <= l2,
/// H[(l, i, a), (l2, j, b)] = sum_n U_n(i, j) V_n(a, b) with U_n(i, j) = sum_k D_l(nk, i) D_l2(nk,
/// j) and V_n(a, b) = a_l(n, a) a_l2(n, b) (a, b include the bias input 1): one GEMM U^T V per
/// layer pair over the samples, K times fewer multiply-adds than J^T J from J's N * K rows.
/// On diagonal blocks only unit pairs i <= j are formed (the rest is the symmetric image).
/// The GEMMs run in Scalar; their sums are moved into double every kFlushChunks chunks.
template <typename Scalar>
class FactoredGaussNewton {
 public:
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  static constexpr int kFlushChunks = 16;

  FactoredGaussNewton(const learning::Mlp& mlp) : mlp_(mlp) {
    const std::vector<int>& m = mlp.layerSizes();
    const int L = mlp.numWeightLayers();
    for (int l = 0; l < L; ++l) {
      for (int l2 = l; l2 < L; ++l2) {
        Pair p;
        p.l = l;
        p.l2 = l2;
        for (int i = 0; i < m[l + 1]; ++i) {
          for (int j = l == l2 ? i : 0; j < m[l2 + 1]; ++j) {
            p.unit_i.push_back(i);
            p.unit_j.push_back(j);
          }
        }
        p.inputs = m[l] + 1;
        p.inputs2 = m[l2] + 1;
        const Eigen::Index nu = static_cast<Eigen::Index>(p.unit_i.size());
        p.C.setZero(nu, p.inputs * p.inputs2);
        p.C_scalar.setZero(nu, p.inputs * p.inputs2);
        max_u_ = std::max(max_u_, nu);
        max_v_ = std::max<Eigen::Index>(max_v_, p.inputs * p.inputs2);
        pairs_.push_back(std::move(p));
      }
    }
  }

  void add(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::MatrixXd>& D) {
    const Eigen::Index B = A[0].rows(), K = mlp_.outputSize();
    const int L = mlp_.numWeightLayers();
    // Activations with the bias input appended, and the deltas split by output:
    // delta_[l * K + k] = rows k, K + k, ... of D[l] (B x m_{l+1}).
    act_.resize(L);
    delta_.resize(static_cast<size_t>(L) * K);
    for (int l = 0; l < L; ++l) {
      act_[l].resize(B, A[l].cols() + 1);
      act_[l].leftCols(A[l].cols()) = A[l].cast<Scalar>();
      act_[l].col(A[l].cols()).setOnes();
      for (Eigen::Index k = 0; k < K; ++k) {
        const Eigen::Map<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>
            rows_k(D[l].data() + k, B, D[l].cols(),
                   Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(D[l].rows(), K));
        delta_[l * K + k] = rows_k.template cast<Scalar>();
      }
    }
    u_buffer_.resize(static_cast<size_t>(B * max_u_));
    v_buffer_.resize(static_cast<size_t>(B * max_v_));
    for (Pair& p : pairs_) {
      const Eigen::Index nu = static_cast<Eigen::Index>(p.unit_i.size());
      Eigen::Map<Mat> U(u_buffer_.data(), B, nu);
      Eigen::Map<Mat> V(v_buffer_.data(), B, p.inputs * p.inputs2);
      for (Eigen::Index u = 0; u < nu; ++u) {
        U.col(u) = delta_[p.l * K].col(p.unit_i[u]).cwiseProduct(delta_[p.l2 * K].col(p.unit_j[u]));
        for (Eigen::Index k = 1; k < K; ++k) {
          U.col(u) += delta_[p.l * K + k]
                          .col(p.unit_i[u])
                          .cwiseProduct(delta_[p.l2 * K + k].col(p.unit_j[u]));
        }
      }
      for (int a = 0; a < p.inputs; ++a) {
        for (int b = 0; b < p.inputs2; ++b) {
          V.col(a * p.inputs2 + b) = act_[p.l].col(a).cwiseProduct(act_[p.l2].col(b));
        }
      }
      p.C_scalar.noalias() += U.transpose() * V;
    }
    if (++chunks_ % kFlushChunks == 0) flush();
  }

  /// Writes the lower triangle of H.
  void scatter(Eigen::MatrixXd& H) {
    flush();
    for (const Pair& p : pairs_) {
      for (Eigen::Index u = 0; u < p.C.rows(); ++u) {
        for (int a = 0; a < p.inputs; ++a) {
          const int row = mlp_.weightIndex(p.l, p.unit_i[u], a);
          for (int b = 0; b < p.inputs2; ++b) {
            const int col = mlp_.weightIndex(p.l2, p.unit_j[u], b);
            H(std::max(row, col), std::min(row, col)) = p.C(u, a * p.inputs2 + b);
          }
        }
      }
    }
  }

 private:
  struct Pair {
    int l = 0, l2 = 0, inputs = 0, inputs2 = 0;
    std::vector<int> unit_i, unit_j;
    Eigen::MatrixXd C;  // unit pairs x input pairs, double sum
    Mat C_scalar;       // the same, summed in Scalar since the last flush
  };

  void flush() {
    for (Pair& p : pairs_) {
      p.C += p.C_scalar.template cast<double>();
      p.C_scalar.setZero();
    }
  }

  const learning::Mlp& mlp_;
  std::vector<Pair> pairs_;
  Eigen::Index max_u_ = 0, max_v_ = 0;
  int chunks_ = 0;
  std::vector<Mat> act_, delta_;
  std::vector<Scalar> u_buffer_, v_buffer_;
};

}  // namespace

double LevenbergMarquardtTrainer::normalEquations(const learning::Mlp& mlp,
                                                  const Eigen::MatrixXd& X_std,
                                                  const Eigen::MatrixXd& T,
                                                  const LevenbergMarquardtParams& params,
                                                  Eigen::MatrixXd& H, Eigen::VectorXd& g) {
  const Eigen::Index P = mlp.numWeights(), N = X_std.rows(), K = mlp.outputSize();
  if (X_std.cols() != mlp.inputSize() || T.rows() != N || T.cols() != K) {
    throw common::InvalidInput(
        "LevenbergMarquardtTrainer::normalEquations: inputs " + std::to_string(N) + " x " +
        std::to_string(X_std.cols()) + ", targets " + std::to_string(T.rows()) + " x " +
        std::to_string(T.cols()) + " do not fit the MLP's " + std::to_string(mlp.inputSize()) +
        " inputs and " + std::to_string(K) + " outputs");
  }
  H.setZero(P, P);
  g.setZero(P);
  double error = 0.0;
  Eigen::MatrixXd X_chunk, T_chunk, J, E;
  Eigen::MatrixXf J_float, H_float;
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> A, D;
  std::unique_ptr<FactoredGaussNewton<float>> factored_float;
  std::unique_ptr<FactoredGaussNewton<double>> factored_double;
  if (params.factored && params.float_accumulation) {
    factored_float = std::make_unique<FactoredGaussNewton<float>>(mlp);
  } else if (params.factored) {
    factored_double = std::make_unique<FactoredGaussNewton<double>>(mlp);
  } else if (params.float_accumulation) {
    H_float.resize(P, P);
  }
  for (Eigen::Index start = 0; start < N; start += params.chunk_samples) {
    const Eigen::Index rows = std::min<Eigen::Index>(params.chunk_samples, N - start);
    X_chunk = X_std.middleRows(start, rows);
    T_chunk = T.middleRows(start, rows);
    if (params.factored) {
      mlp.jacobianFactors(X_chunk, T_chunk, A, D, r);
      error += 0.5 * r.squaredNorm();
      if (factored_float) factored_float->add(A, D);
      if (factored_double) factored_double->add(A, D);
      // g = J^T r per layer: sum over outputs of delta * r, then times the activations.
      for (int l = 0; l < mlp.numWeightLayers(); ++l) {
        const int in = mlp.layerSizes()[l], out = mlp.layerSizes()[l + 1];
        E.resize(rows, out);
        for (int i = 0; i < out; ++i) {
          const Eigen::Map<const Eigen::MatrixXd> d(D[l].col(i).data(), K, rows);
          const Eigen::Map<const Eigen::MatrixXd> rr(r.data(), K, rows);
          E.col(i) = d.cwiseProduct(rr).colwise().sum().transpose();
        }
        const Eigen::MatrixXd gW = E.transpose() * A[l];  // out x in
        for (int i = 0; i < out; ++i) {
          for (int j = 0; j <= in; ++j) {
            g[mlp.weightIndex(l, i, j)] += j < in ? gW(i, j) : E.col(i).sum();
          }
        }
      }
    } else {
      mlp.jacobian(X_chunk, T_chunk, J, r);
      error += 0.5 * r.squaredNorm();
      g.noalias() += J.transpose() * r;
      if (params.float_accumulation) {
        J_float = J.cast<float>();
        H_float.triangularView<Eigen::Lower>().setZero();
        H_float.selfadjointView<Eigen::Lower>().rankUpdate(J_float.transpose());
        H.triangularView<Eigen::Lower>() += H_float.cast<double>();
      } else {
        H.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
      }
    }
  }
  if (factored_float) factored_float->scatter(H);
  if (factored_double) factored_double->scatter(H);
  return error;
}

TrainingReport LevenbergMarquardtTrainer::train(learning::Mlp& mlp, const Eigen::MatrixXd& X_raw,
                                                const Eigen::MatrixXd& T,
                                                const EpochCallback& callback) const {
  const LevenbergMarquardtParams& p = params_;
  double mu = p.mu_initial;
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, w0, dw;
  double error = 0.0;
  bool have_normal_equations = false;  // H, g, error belong to the current weights
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt;

  const EpochStep epoch = [&](learning::Mlp& m, const Eigen::MatrixXd& X,
                              const Eigen::MatrixXd& Tt) {
    if (!have_normal_equations) {
      error = normalEquations(m, X, Tt, p, H, g);
      have_normal_equations = true;
    }
    w0 = m.weights();
    for (int trial = 0; trial < p.max_trials_per_epoch && mu <= p.mu_max; ++trial) {
      A = H;
      A.diagonal().array() += mu;
      llt.compute(A);
      if (llt.info() == Eigen::Success) {
        dw = llt.solve(-g);
        if (dw.allFinite()) {
          m.setWeights(w0 + dw);
          const double trial_error = m.sumSquaredError(X, Tt);
          if (trial_error < error) {
            mu = std::max(mu * p.mu_decrease, p.mu_min);
            have_normal_equations = false;
            return EpochOutcome{trial_error, {}};
          }
        }
      }
      mu *= p.mu_increase;
    }
    m.setWeights(w0);
    EpochOutcome outcome{error, {}};
    if (mu > p.mu_max) outcome.stop_reason = "mu exceeded mu_max";
    return outcome;
  };
  return runTraining(mlp, X_raw, T, options_, callback, epoch);
}

}  // namespace ir_terrain::offline::training
