#pragma once
// The planner's layers (docs/planner.md, "Network"), hand-rolled on Eigen: Linear, ReLU,
// Embedding (a lookup table) and an LSTM cell, each with an exact backward pass.
//
// Conventions:
//  - A batch is a matrix with one column per environment (column-major, so a column block
//    is contiguous).
//  - Parameters live in one flat array owned by the network; a layer knows its offset and
//    maps its weights from the array (`p`), and adds its gradients into a flat array of the
//    same layout (`g`). Backward passes *accumulate* parameter gradients (over time steps
//    and columns) and *overwrite* input gradients.
//  - Templated on the scalar: float for training, double for finite-difference checks.
//  - Callers pass preallocated outputs; nothing here allocates.

#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace aos::plan::nn {

template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
template <typename T>
using In = Eigen::Ref<const Matrix<T>>;
template <typename T>
using Out = Eigen::Ref<Matrix<T>>;

/// y = W x + b. W is out x in (column-major at `offset`), then b.
template <typename T>
struct Linear {
  int in = 0, out = 0, offset = 0;

  int parameter_count() const { return out * in + out; }
  Eigen::Map<const Matrix<T>> W(const T* p) const { return {p + offset, out, in}; }
  Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>> b(const T* p) const { return {p + offset + out * in, out}; }

  void forward(const T* p, const In<T>& x, Out<T> y) const {
    y.noalias() = W(p) * x;
    y.colwise() += b(p);
  }
  /// dW += dy x^T, db += sum of dy's columns; dx = W^T dy when `dx` is given.
  void backward(const T* p, T* g, const In<T>& x, const In<T>& dy, Out<T>* dx) const {
    Eigen::Map<Matrix<T>> dW(g + offset, out, in);
    Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>> db(g + offset + out * in, out);
    dW.noalias() += dy * x.transpose();
    db += dy.rowwise().sum();
    if (dx != nullptr) dx->noalias() = W(p).transpose() * dy;
  }
};

/// y = max(x, 0), in place; the backward pass masks dy where the output was 0.
template <typename T>
void relu_in_place(Out<T> x) {
  x = x.cwiseMax(T(0));
}
template <typename T>
void relu_backward_in_place(const In<T>& y, Out<T> dy) {
  dy = (y.array() > T(0)).select(dy, T(0));
}

/// A lookup table: column k of the dim x vocabulary table is the embedding of index k.
template <typename T>
struct Embedding {
  int vocabulary = 0, dim = 0, offset = 0;

  int parameter_count() const { return vocabulary * dim; }
  Eigen::Map<const Matrix<T>> table(const T* p) const { return {p + offset, dim, vocabulary}; }

  /// y.col(j) = table.col(index[j]); every index in [0, vocabulary).
  void forward(const T* p, const int* index, Out<T> y) const {
    const auto E = table(p);
    for (Eigen::Index j = 0; j < y.cols(); ++j) y.col(j) = E.col(index[j]);
  }
  void backward(T* g, const int* index, const In<T>& dy) const {
    Eigen::Map<Matrix<T>> dE(g + offset, dim, vocabulary);
    for (Eigen::Index j = 0; j < dy.cols(); ++j) dE.col(index[j]) += dy.col(j);
  }
};

/// What one LSTM step keeps for its backward pass (allocated once by the owner).
template <typename T>
struct LstmCache {
  Matrix<T> x, h_prev, c_prev;  ///< Inputs (after the episode-start mask).
  Matrix<T> gates;              ///< 4H x B: i, f, o (sigmoid), g (tanh), activated.
  Matrix<T> c, tanh_c, h;

  void resize(int input, int hidden, int batch) {
    x.resize(input, batch), h_prev.resize(hidden, batch), c_prev.resize(hidden, batch);
    gates.resize(4 * hidden, batch), c.resize(hidden, batch), tanh_c.resize(hidden, batch), h.resize(hidden, batch);
  }
};

/// Scratch of the LSTM backward pass (allocated once by the owner).
template <typename T>
struct LstmScratch {
  Matrix<T> dgates, dc;
  void resize(int hidden, int batch) { dgates.resize(4 * hidden, batch), dc.resize(hidden, batch); }
};

/// The standard LSTM cell: z = Wx x + Wh h_prev + b (gates i, f, o, g in that order),
/// c = f * c_prev + i * g, h = o * tanh(c). The forget gate's bias starts at 1 (set by the
/// network's initialisation).
template <typename T>
struct Lstm {
  int in = 0, hidden = 0, offset = 0;

  int parameter_count() const { return 4 * hidden * (in + hidden + 1); }
  Eigen::Map<const Matrix<T>> Wx(const T* p) const { return {p + offset, 4 * hidden, in}; }
  Eigen::Map<const Matrix<T>> Wh(const T* p) const { return {p + offset + 4 * hidden * in, 4 * hidden, hidden}; }
  Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>> b(const T* p) const {
    return {p + offset + 4 * hidden * (in + hidden), 4 * hidden};
  }

  /// Fills cache.gates, c, tanh_c, h from cache.x, h_prev, c_prev (set by the caller).
  void forward(const T* p, LstmCache<T>& cache) const {
    const int H = hidden;
    cache.gates.noalias() = Wx(p) * cache.x;
    cache.gates.noalias() += Wh(p) * cache.h_prev;
    cache.gates.colwise() += b(p);
    auto sig = cache.gates.topRows(3 * H).array();
    sig = T(1) / (T(1) + (-sig).exp());
    cache.gates.bottomRows(H) = cache.gates.bottomRows(H).array().tanh();
    const auto i = cache.gates.topRows(H).array();
    const auto f = cache.gates.middleRows(H, H).array();
    const auto o = cache.gates.middleRows(2 * H, H).array();
    const auto g = cache.gates.bottomRows(H).array();
    cache.c = f * cache.c_prev.array() + i * g;
    cache.tanh_c = cache.c.array().tanh();
    cache.h = o * cache.tanh_c.array();
  }

  /// Given dh and dc (the gradients reaching h and c of this step), accumulates the
  /// parameter gradients and writes dx, dh_prev and dc_prev (any may alias nothing else).
  void backward(const T* p, T* g_out, const LstmCache<T>& cache, const In<T>& dh, const In<T>& dc_in,
                LstmScratch<T>& s, Out<T> dx, Out<T> dh_prev, Out<T> dc_prev) const {
    const int H = hidden;
    const auto i = cache.gates.topRows(H).array();
    const auto f = cache.gates.middleRows(H, H).array();
    const auto o = cache.gates.middleRows(2 * H, H).array();
    const auto g = cache.gates.bottomRows(H).array();
    const auto tc = cache.tanh_c.array();
    s.dc = dc_in.array() + dh.array() * o * (T(1) - tc * tc);
    s.dgates.topRows(H) = (s.dc.array() * g * i * (T(1) - i)).matrix();
    s.dgates.middleRows(H, H) = (s.dc.array() * cache.c_prev.array() * f * (T(1) - f)).matrix();
    s.dgates.middleRows(2 * H, H) = (dh.array() * tc * o * (T(1) - o)).matrix();
    s.dgates.bottomRows(H) = (s.dc.array() * i * (T(1) - g * g)).matrix();
    dc_prev = (s.dc.array() * f).matrix();
    Eigen::Map<Matrix<T>> dWx(g_out + offset, 4 * H, in);
    Eigen::Map<Matrix<T>> dWh(g_out + offset + 4 * H * in, 4 * H, H);
    Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>> db(g_out + offset + 4 * H * (in + H), 4 * H);
    dWx.noalias() += s.dgates * cache.x.transpose();
    dWh.noalias() += s.dgates * cache.h_prev.transpose();
    db += s.dgates.rowwise().sum();
    dx.noalias() = Wx(p).transpose() * s.dgates;
    dh_prev.noalias() = Wh(p).transpose() * s.dgates;
  }
};

/// Row-wise-stable softmax of each column of `logits` into `probabilities`.
template <typename T>
void softmax_columns(const In<T>& logits, Out<T> probabilities) {
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const T m = logits.col(j).maxCoeff();
    probabilities.col(j) = (logits.col(j).array() - m).exp();
    probabilities.col(j) /= probabilities.col(j).sum();
  }
}

}  // namespace aos::plan::nn
