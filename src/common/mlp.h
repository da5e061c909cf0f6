#pragma once
// A perceptron with at most one hidden layer, float32, for the detector's heads and the
// stop controller: y = W2 * relu(W1 * x + b1) + b2, or y = W2 * x + b2 without a hidden
// layer. Parameters are fitted elsewhere (solvers/); this is inference only.

#include <Eigen/Core>

namespace aos {

struct Mlp {
  Eigen::MatrixXf w1;  ///< hidden x inputs (empty without a hidden layer).
  Eigen::VectorXf b1;  ///< hidden.
  Eigen::MatrixXf w2;  ///< outputs x (hidden, or inputs without a hidden layer).
  Eigen::VectorXf b2;  ///< outputs.

  int hidden() const { return static_cast<int>(w1.rows()); }
  int inputs() const { return hidden() > 0 ? static_cast<int>(w1.cols()) : static_cast<int>(w2.cols()); }
  int outputs() const { return static_cast<int>(w2.rows()); }
  /// Number of parameters; the packing of pack()/unpack() is w1 (row-major), b1, w2
  /// (row-major), b2.
  int parameter_count() const {
    return static_cast<int>(w1.size() + b1.size() + w2.size() + b2.size());
  }

  /// Shapes an all-zero network.
  static Mlp zeros(int inputs, int hidden, int outputs) {
    Mlp m;
    if (hidden > 0) {
      m.w1 = Eigen::MatrixXf::Zero(hidden, inputs);
      m.b1 = Eigen::VectorXf::Zero(hidden);
      m.w2 = Eigen::MatrixXf::Zero(outputs, hidden);
    } else {
      m.w2 = Eigen::MatrixXf::Zero(outputs, inputs);
    }
    m.b2 = Eigen::VectorXf::Zero(outputs);
    return m;
  }

  /// y = f(x); `hidden_scratch` is resized once and reused.
  void forward(const Eigen::Ref<const Eigen::VectorXf>& x, Eigen::Ref<Eigen::VectorXf> y,
               Eigen::VectorXf& hidden_scratch) const {
    if (hidden() > 0) {
      hidden_scratch.resize(hidden());
      hidden_scratch.noalias() = w1 * x;
      hidden_scratch = (hidden_scratch + b1).cwiseMax(0.0f);
      y.noalias() = w2 * hidden_scratch;
    } else {
      y.noalias() = w2 * x;
    }
    y += b2;
  }
};

}  // namespace aos
