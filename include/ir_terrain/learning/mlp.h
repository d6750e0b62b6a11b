// A fully connected multilayer perceptron with logistic sigmoid units in every layer (hidden and
// output), for classifying U-SURF descriptors into terrain classes. The method's shape 36-40-20-N
// maps a 36-dimensional descriptor to N class memberships in (0, 1) (N = 3: grass, trees, road).
//
// Conventions used throughout:
//   * Sample matrices have one sample per row (N x inputSize, N x outputSize).
//   * Layers are numbered 0 (input) .. L (output); weight layer l maps layer l to layer l + 1:
//     a_{l+1} = sigmoid(W_l a_l + b_l), W_l of size layerSizes()[l+1] x layerSizes()[l].
//   * The flat parameter vector (weights()) stores, for l = 0 .. L-1 in order, W_l row-major
//     (entry (i, j) at offset + i * layerSizes()[l] + j) followed by b_l.
//   * The model stores an input standardisation x_std = (x - mean) / scale. predict() takes raw
//     descriptors and applies it; the double-precision training functions (forward, gradient,
//     jacobian, sumSquaredError) take already standardised inputs (see standardize()).
//   * The error is the sum of squares E = 1/2 sum_{n,k} (y_nk - t_nk)^2 against targets T
//     (one-hot for classification).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace ir_terrain::learning {

/// Reusable buffers of the float forward pass; one per thread that calls Mlp::predict.
struct PredictWorkspace {
  std::vector<float> buffer[2];
};

class Mlp {
 public:
  /// Layer widths from input to output, e.g. {36, 40, 20, 3}. Throws InvalidParameter unless
  /// there are >= 2 layers of >= 1 unit each. The weights are all zero and isInitialized() is
  /// false until initialize() or setWeights() is called; the standardisation is the identity.
  explicit Mlp(std::vector<int> layer_sizes = {36, 40, 20, 3});

  const std::vector<int>& layerSizes() const { return layer_sizes_; }
  int inputSize() const { return layer_sizes_.front(); }
  int outputSize() const { return layer_sizes_.back(); }
  /// Number of weight layers L (= layerSizes().size() - 1).
  int numWeightLayers() const { return static_cast<int>(layer_sizes_.size()) - 1; }
  /// Length of the flat parameter vector: sum over l of (m_l + 1) * m_{l+1}.
  int numWeights() const { return num_weights_; }

  /// The flat parameter vector (layout in the file comment).
  const Eigen::VectorXd& weights() const { return weights_; }
  /// Throws InvalidInput unless w.size() == numWeights(), InvalidParameter for non-finite values.
  void setWeights(const Eigen::VectorXd& w);
  /// True after initialize() or setWeights().
  bool isInitialized() const { return initialized_; }

  /// Deterministic random initialisation: every weight and bias of layer l is drawn uniformly
  /// from [-r, r], r = sqrt(3 / m_l) (unit pre-activation variance for unit-variance inputs).
  /// The uniform numbers are built from the raw 32-bit output of std::mt19937 (53-bit
  /// mantissas), so the same seed gives the same weights on every platform and standard library.
  void initialize(std::uint32_t seed);

  /// x_std = (x - mean) / scale, element-wise. Throws InvalidInput for a size other than
  /// inputSize(), InvalidParameter for a scale entry that is not finite and > 0.
  void setStandardization(const Eigen::VectorXd& mean, const Eigen::VectorXd& scale);
  /// mean = column means of X (rows = samples), scale = population standard deviation, floored
  /// at 1e-8 so constant features do not divide by zero. Throws InvalidInput for an empty X or
  /// a column count other than inputSize().
  void fitStandardization(const Eigen::MatrixXd& X);
  const Eigen::VectorXd& inputMean() const { return mean_; }
  const Eigen::VectorXd& inputScale() const { return scale_; }
  /// Applies the stored standardisation to raw inputs (rows = samples).
  Eigen::MatrixXd standardize(const Eigen::MatrixXd& X_raw) const;

  /// Fast path for classification: memberships (CV_32F, N x outputSize, values in [0, 1]) of raw
  /// descriptors (CV_32FC1, N x inputSize, any row stride; N = 0 gives a 0-row result). Computes
  /// in float with the standardisation folded into the first layer and the sigmoid as
  /// 1/2 + 1/2 tanh(z/2); agrees with forward(standardize(X)) within 1e-5. Processes blocks of
  /// 256 rows with GEMM; no heap allocation once the workspace has grown and `memberships`
  /// already has the right size and type. Throws InvalidInput naming the sizes and type.
  /// This overload uses a buffer inside the Mlp, so it must not be called concurrently on the
  /// same instance; use the workspace overload for that.
  void predict(const cv::Mat& descriptors, cv::Mat& memberships) const;
  void predict(const cv::Mat& descriptors, cv::Mat& memberships, PredictWorkspace& ws) const;

  // --- Training-side math in double on standardised inputs (rows = samples). Each throws
  // InvalidInput when X has not inputSize() columns or T is not X.rows() x outputSize().

  /// Outputs Y (N x outputSize).
  Eigen::MatrixXd forward(const Eigen::MatrixXd& X_std) const;
  /// E = 1/2 sum (y - t)^2.
  double sumSquaredError(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T) const;
  /// grad = dE/dw (numWeights()) by backpropagation; returns E.
  double gradient(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T,
                  Eigen::VectorXd& grad) const;
  /// Residuals r = y - t (size N * outputSize, sample-major: r[n * K + k]) and their Jacobian
  /// J = dr/dw (N * K rows in the same order, numWeights() columns), by backpropagation of each
  /// output separately. J^T r equals gradient(). Memory is N * K * numWeights() doubles: call it
  /// on chunks of samples for large sets.
  void jacobian(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T, Eigen::MatrixXd& J,
                Eigen::VectorXd& r) const;
  /// The factors of that Jacobian. J's row n * K + k restricted to the weight layer l is the
  /// Kronecker product [deltas[l].row(n * K + k)] (x) [activations[l].row(n), 1] rearranged by
  /// weightIndex(): J(n * K + k, weightIndex(l, i, j)) = deltas[l](n * K + k, i) * a_l(n, j)
  /// with a_l(n, m_l) = 1 for the bias. activations[l] is N x m_l (activations[0] = X_std),
  /// deltas[l] = d y / d z_{l+1} is N * K x m_{l+1}; r as above.
  void jacobianFactors(const Eigen::MatrixXd& X_std, const Eigen::MatrixXd& T,
                       std::vector<Eigen::MatrixXd>& activations,
                       std::vector<Eigen::MatrixXd>& deltas, Eigen::VectorXd& r) const;
  /// Index in weights() of W_l(unit, input), or of b_l(unit) when input == m_l.
  int weightIndex(int layer, int unit, int input) const;

 private:
  void checkSamples(const Eigen::MatrixXd& X, const Eigen::MatrixXd* T, const char* what) const;
  /// Activations of layers 1..L in A[1..L] (A[l] rows x m_l); A[0] is left untouched.
  void forwardAll(const Eigen::Ref<const Eigen::MatrixXd>& X_std,
                  std::vector<Eigen::MatrixXd>& A) const;
  void rebuildFloatCache();

  std::vector<int> layer_sizes_;
  std::vector<int> offsets_;  // offset of W_l in weights_; b_l follows at + m_{l+1} * m_l
  int num_weights_ = 0;
  Eigen::VectorXd weights_;
  bool initialized_ = false;
  Eigen::VectorXd mean_, scale_;
  // Float copies for predict(): Wt_[l] = W_l^T (m_l x m_{l+1}); layer 0 has the standardisation
  // folded in.
  std::vector<Eigen::MatrixXf> float_wt_;
  std::vector<Eigen::RowVectorXf> float_b_;
  mutable PredictWorkspace workspace_;
};

}  // namespace ir_terrain::learning
