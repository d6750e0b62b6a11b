#include "ir_terrain/learning/mlp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::learning {

namespace {

using RowMatD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMapF = Eigen::Map<const RowMatF, 0, Eigen::OuterStride<>>;
using MapF = Eigen::Map<RowMatF, 0, Eigen::OuterStride<>>;

constexpr int kPredictBlockRows = 256;
// Rows per block of the double-precision training math (keeps the activations in cache).
constexpr Eigen::Index kTrainChunkRows = 512;

std::string shapeString(const std::vector<int>& sizes) {
  std::ostringstream s;
  for (size_t i = 0; i < sizes.size(); ++i) s << (i ? "-" : "") << sizes[i];
  return s.str();
}

/// Uniform double in [0, 1) from two raw 32-bit mt19937 outputs (53 random bits).
double uniform01(std::mt19937& rng) {
  const std::uint32_t a = rng() >> 5, b = rng() >> 6;
  return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

template <typename Derived>
void sigmoidInPlace(Eigen::MatrixBase<Derived>& z) {
  z.array() = (1.0 + (-z.array()).exp()).inverse();
}

/// out = sigmoid(in * wt + b), with sigmoid(z) = 1/2 + 1/2 tanh(z / 2): Eigen's vectorised float
/// tanh is about 2.5x faster than exp and a division, and within 2e-7 of the exact sigmoid. The
/// sigmoid runs as one linear loop when `out` is contiguous (always the case for the workspace
/// and freshly created output).
void floatLayer(const ConstMapF& in, const Eigen::MatrixXf& wt, const Eigen::RowVectorXf& b,
                MapF out) {
  out.rowwise() = b;
  out.noalias() += in * wt;
  if (out.outerStride() == out.cols()) {
    Eigen::Map<Eigen::ArrayXf> z(out.data(), out.size());
    z = 0.5f + 0.5f * (0.5f * z).tanh();
  } else {
    out.array() = 0.5f + 0.5f * (0.5f * out.array()).tanh();
  }
}

}  // namespace

Mlp::Mlp(std::vector<int> layer_sizes) : layer_sizes_(std::move(layer_sizes)) {
  if (layer_sizes_.size() < 2) {
    throw common::InvalidParameter("Mlp.layer_sizes has " + std::to_string(layer_sizes_.size()) +
                                   " entries: need >= 2 (input and output)");
  }
  for (size_t i = 0; i < layer_sizes_.size(); ++i) {
    if (layer_sizes_[i] < 1) {
      common::failParameter("Mlp.layer_sizes[" + std::to_string(i) + "]",
                            common::formatValue(layer_sizes_[i]), "must be >= 1");
    }
  }
  std::int64_t total = 0;  // 64 bits: the check below must not overflow itself
  for (int l = 0; l < numWeightLayers(); ++l) {
    offsets_.push_back(static_cast<int>(total));
    total += (static_cast<std::int64_t>(layer_sizes_[l]) + 1) * layer_sizes_[l + 1];
    if (total > std::numeric_limits<int>::max()) {
      common::failParameter("Mlp.layer_sizes", shapeString(layer_sizes_),
                            "needs more weights than an int counts");
    }
  }
  num_weights_ = static_cast<int>(total);
  weights_ = Eigen::VectorXd::Zero(num_weights_);
  mean_ = Eigen::VectorXd::Zero(inputSize());
  scale_ = Eigen::VectorXd::Ones(inputSize());
  rebuildFloatCache();
}

void Mlp::setWeights(const Eigen::VectorXd& w) {
  if (w.size() != num_weights_) {
    throw common::InvalidInput("Mlp::setWeights: " + std::to_string(w.size()) +
                               " weights given, the " + shapeString(layer_sizes_) + " MLP has " +
                               std::to_string(num_weights_));
  }
  if (!w.allFinite()) throw common::InvalidParameter("Mlp::setWeights: weights must be finite");
  weights_ = w;
  initialized_ = true;
  rebuildFloatCache();
}

void Mlp::initialize(std::uint32_t seed) {
  std::mt19937 rng(seed);
  for (int l = 0; l < numWeightLayers(); ++l) {
    const double r = std::sqrt(3.0 / layer_sizes_[l]);
    const int count = (layer_sizes_[l] + 1) * layer_sizes_[l + 1];
    for (int i = 0; i < count; ++i) weights_[offsets_[l] + i] = r * (2.0 * uniform01(rng) - 1.0);
  }
  initialized_ = true;
  rebuildFloatCache();
}

void Mlp::setStandardization(const Eigen::VectorXd& mean, const Eigen::VectorXd& scale) {
  if (mean.size() != inputSize() || scale.size() != inputSize()) {
    throw common::InvalidInput("Mlp::setStandardization: mean has " + std::to_string(mean.size()) +
                               " and scale " + std::to_string(scale.size()) +
                               " entries, the MLP has " + std::to_string(inputSize()) + " inputs");
  }
  if (!mean.allFinite()) throw common::InvalidParameter("Mlp standardisation mean must be finite");
  for (int i = 0; i < scale.size(); ++i) {
    if (!(std::isfinite(scale[i]) && scale[i] > 0)) {
      common::failParameter("Mlp standardisation scale[" + std::to_string(i) + "]",
                            common::formatValue(scale[i]), "must be finite and > 0");
    }
  }
  mean_ = mean;
  scale_ = scale;
  rebuildFloatCache();
}

void Mlp::fitStandardization(const Eigen::MatrixXd& X) {
  if (X.rows() == 0 || X.cols() != inputSize()) {
    throw common::InvalidInput("Mlp::fitStandardization: inputs are " + std::to_string(X.rows()) +
                               " x " + std::to_string(X.cols()) + ", need >= 1 rows and " +
                               std::to_string(inputSize()) + " columns");
  }
  const Eigen::VectorXd mean = X.colwise().mean().transpose();
  const Eigen::VectorXd var =
      (X.rowwise() - mean.transpose()).colwise().squaredNorm().transpose() / double(X.rows());
  setStandardization(mean, var.cwiseSqrt().cwiseMax(1e-8));
}

Eigen::MatrixXd Mlp::standardize(const Eigen::MatrixXd& X_raw) const {
  checkSamples(X_raw, nullptr, "Mlp::standardize");
  return (X_raw.rowwise() - mean_.transpose()).array().rowwise() / scale_.transpose().array();
}

void Mlp::rebuildFloatCache() {
  const int L = numWeightLayers();
  float_wt_.resize(L);
  float_b_.resize(L);
  for (int l = 0; l < L; ++l) {
    const int in = layer_sizes_[l], out = layer_sizes_[l + 1];
    Eigen::Map<const RowMatD> W(weights_.data() + offsets_[l], out, in);
    Eigen::Map<const Eigen::VectorXd> b(weights_.data() + offsets_[l] + out * in, out);
    if (l == 0) {
      // W (x - mean) / scale + b = (W diag(1/scale)) x + (b - W diag(1/scale) mean).
      const Eigen::MatrixXd Ws = W * scale_.cwiseInverse().asDiagonal();
      float_wt_[l] = Ws.transpose().cast<float>();
      float_b_[l] = (b - Ws * mean_).transpose().cast<float>();
    } else {
      float_wt_[l] = W.transpose().cast<float>();
      float_b_[l] = b.transpose().cast<float>();
    }
  }
}

void Mlp::predict(const cv::Mat& descriptors, cv::Mat& memberships) const {
  predict(descriptors, memberships, workspace_);
}

void Mlp::predict(const cv::Mat& descriptors, cv::Mat& memberships, PredictWorkspace& ws) const {
  if (descriptors.type() != CV_32FC1 || descriptors.dims != 2 ||
      (descriptors.cols != inputSize() && descriptors.rows > 0)) {
    throw common::InvalidInput("Mlp::predict: descriptors are " + std::to_string(descriptors.rows) +
                               " x " + std::to_string(descriptors.cols) + " of type " +
                               cv::typeToString(descriptors.type()) + ", need N x " +
                               std::to_string(inputSize()) + " CV_32FC1");
  }
  const int N = descriptors.rows, K = outputSize(), L = numWeightLayers();
  memberships.create(N, K, CV_32F);
  if (N == 0) return;

  int widest = 1;
  for (int l = 1; l < L; ++l) widest = std::max(widest, layer_sizes_[l]);
  const size_t needed = static_cast<size_t>(kPredictBlockRows) * widest;
  for (auto& b : ws.buffer) {
    if (b.size() < needed) b.resize(needed);
  }
  const Eigen::Index out_stride = static_cast<Eigen::Index>(memberships.step1());
  for (int start = 0; start < N; start += kPredictBlockRows) {
    const int rows = std::min(kPredictBlockRows, N - start);
    const float* in_data = descriptors.ptr<float>(start);
    Eigen::Index in_cols = inputSize(), in_stride = static_cast<Eigen::Index>(descriptors.step1());
    for (int l = 0; l < L; ++l) {
      const ConstMapF in(in_data, rows, in_cols, Eigen::OuterStride<>(in_stride));
      if (l == L - 1) {
        floatLayer(in, float_wt_[l], float_b_[l],
                   MapF(memberships.ptr<float>(start), rows, K, Eigen::OuterStride<>(out_stride)));
      } else {
        const int width = layer_sizes_[l + 1];
        float* buf = ws.buffer[l % 2].data();
        floatLayer(in, float_wt_[l], float_b_[l],
                   MapF(buf, rows, width, Eigen::OuterStride<>(width)));
        in_data = buf;
        in_cols = in_stride = width;
      }
    }
  }
}

void Mlp::checkSamples(const Eigen::MatrixXd& X, const Eigen::MatrixXd* T, const char* what) const {
  if (X.cols() != inputSize()) {
    throw common::InvalidInput(std::string(what) + ": inputs have " + std::to_string(X.cols()) +
                               " columns, the MLP has " + std::to_string(inputSize()) + " inputs");
  }
  if (T && (T->rows() != X.rows() || T->cols() != outputSize())) {
    throw common::InvalidInput(std::string(what) + ": targets are " + std::to_string(T->rows()) +
                               " x " + std::to_string(T->cols()) + ", need " +
                               std::to_string(X.rows()) + " x " + std::to_string(outputSize()) +
                               " (one row per input, one column per output)");
  }
}

void Mlp::forwardAll(const Eigen::Ref<const Eigen::MatrixXd>& X_std,
                     std::vector<Eigen::MatrixXd>& A) const {
  const int L = numWeightLayers();
  A.resize(L + 1);
  for (int l = 0; l < L; ++l) {
    const int in = layer_sizes_[l], out = layer_sizes_[l + 1];
    Eigen::Map<const RowMatD> W(weights_.data() + offsets_[l], out, in);
    Eigen::Map<const Eigen::RowVectorXd> b(weights_.data() + offsets_[l] + out * in, out);
    A[l + 1].resize(X_std.rows(), out);
    A[l + 1].rowwise() = b;
    if (l == 0) {
      A[1].noalias() += X_std * W.transpose();
    } else {
      A[l + 1].noalias() += A[l] * W.transpose();
    }
    sigmoidInPlace(A[l + 1]);
  }
}

Eigen::MatrixXd Mlp::forward(const Eigen::MatrixXd& X_std) const {
  checkSamples(X_std, nullptr, "Mlp::forward");
  Eigen::MatrixXd Y(X_std.rows(), outputSize());
  std::vector<Eigen::MatrixXd> A;
  for (Eigen::Index s = 0; s < X_std.rows(); s += kTrainChunkRows) {
    const Eigen::Index rows = std::min<Eigen::Index>(kTrainChunkRows, X_std.rows() - s);
    forwardAll(X_std.middleRows(s, rows), A);
    Y.middleRows(s, rows) = A.back();
  }
  return Y;
}

double Mlp::sumSquaredError(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T) const {
  checkSamples(X_std, &T, "Mlp::sumSquaredError");
  std::vector<Eigen::MatrixXd> A;
  double error = 0.0;
  for (Eigen::Index s = 0; s < X_std.rows(); s += kTrainChunkRows) {
    const Eigen::Index rows = std::min<Eigen::Index>(kTrainChunkRows, X_std.rows() - s);
    forwardAll(X_std.middleRows(s, rows), A);
    error += 0.5 * (A.back() - T.middleRows(s, rows)).squaredNorm();
  }
  return error;
}

double Mlp::gradient(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T,
                     Eigen::VectorXd& grad) const {
  checkSamples(X_std, &T, "Mlp::gradient");
  const int L = numWeightLayers();
  grad.setZero(num_weights_);
  std::vector<Eigen::MatrixXd> A;
  Eigen::MatrixXd delta, below;
  double error = 0.0;
  for (Eigen::Index s = 0; s < X_std.rows(); s += kTrainChunkRows) {
    const Eigen::Index rows = std::min<Eigen::Index>(kTrainChunkRows, X_std.rows() - s);
    const auto X = X_std.middleRows(s, rows);
    forwardAll(X, A);
    // delta = dE/dz of the layer above the current weight layer, rows x m_{l+1}.
    delta = A[L] - T.middleRows(s, rows);
    error += 0.5 * delta.squaredNorm();
    delta.array() *= A[L].array() * (1.0 - A[L].array());
    for (int l = L - 1; l >= 0; --l) {
      const int in = layer_sizes_[l], out = layer_sizes_[l + 1];
      Eigen::Map<RowMatD> gW(grad.data() + offsets_[l], out, in);
      Eigen::Map<Eigen::RowVectorXd> gb(grad.data() + offsets_[l] + out * in, out);
      if (l == 0) {
        gW.noalias() += delta.transpose() * X;
      } else {
        gW.noalias() += delta.transpose() * A[l];
      }
      gb += delta.colwise().sum();
      if (l > 0) {
        Eigen::Map<const RowMatD> W(weights_.data() + offsets_[l], out, in);
        below.noalias() = delta * W;
        below.array() *= A[l].array() * (1.0 - A[l].array());
        delta.swap(below);
      }
    }
  }
  return error;
}

void Mlp::jacobianFactors(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T,
                          std::vector<Eigen::MatrixXd>& activations,
                          std::vector<Eigen::MatrixXd>& deltas, Eigen::VectorXd& r) const {
  checkSamples(X_std, &T, "Mlp::jacobianFactors");
  const int L = numWeightLayers();
  const Eigen::Index N = X_std.rows(), K = outputSize(), NK = N * K;
  forwardAll(X_std, activations);
  activations[0] = X_std;
  const Eigen::MatrixXd Y = std::move(activations[L]);
  activations.resize(L);
  r.resize(NK);
  deltas.resize(L);
  // deltas[l](n * K + k, i) = d y_nk / d z_{l+1,i}: the output layer's is diagonal per sample.
  Eigen::MatrixXd& D = deltas[L - 1];
  D.setZero(NK, K);
  for (Eigen::Index n = 0; n < N; ++n) {
    for (Eigen::Index k = 0; k < K; ++k) {
      r[n * K + k] = Y(n, k) - T(n, k);
      D(n * K + k, k) = Y(n, k) * (1.0 - Y(n, k));
    }
  }
  for (int l = L - 1; l > 0; --l) {
    const int in = layer_sizes_[l], out = layer_sizes_[l + 1];
    Eigen::Map<const RowMatD> W(weights_.data() + offsets_[l], out, in);
    Eigen::MatrixXd& below = deltas[l - 1];
    below.noalias() = deltas[l] * W;  // NK x m_l
    const Eigen::MatrixXd& Al = activations[l];
    for (int j = 0; j < in; ++j) {
      for (Eigen::Index n = 0; n < N; ++n) {
        const double a = Al(n, j);
        below.col(j).segment(n * K, K) *= a * (1.0 - a);
      }
    }
  }
}

void Mlp::jacobian(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T, Eigen::MatrixXd& J,
                   Eigen::VectorXd& r) const {
  checkSamples(X_std, &T, "Mlp::jacobian");
  std::vector<Eigen::MatrixXd> A, D;
  jacobianFactors(X_std, T, A, D, r);
  const Eigen::Index N = X_std.rows(), K = outputSize(), NK = N * K;
  J.resize(NK, num_weights_);
  Eigen::VectorXd a_col(NK);
  for (int l = 0; l < numWeightLayers(); ++l) {
    const int in = layer_sizes_[l], out = layer_sizes_[l + 1];
    // Column of J for W_l(i, j) is D_l(:, i) .* a_l(sample of the row, j).
    for (int j = 0; j < in; ++j) {
      for (Eigen::Index n = 0; n < N; ++n) a_col.segment(n * K, K).setConstant(A[l](n, j));
      for (int i = 0; i < out; ++i) {
        J.col(offsets_[l] + i * in + j) = D[l].col(i).cwiseProduct(a_col);
      }
    }
    J.middleCols(offsets_[l] + out * in, out) = D[l];
  }
}

int Mlp::weightIndex(int layer, int unit, int input) const {
  const int in = layer_sizes_[layer];
  return input < in ? offsets_[layer] + unit * in + input
                    : offsets_[layer] + layer_sizes_[layer + 1] * in + unit;
}

}  // namespace ir_terrain::learning
