#pragma once
// The differentiable planner of CMP (Gupta et al. 2017; docs/baselines.md, "CMP"): a value
// iteration network (Tamar et al. 2016) over an egocentric top-down map, hand-rolled with
// its backward pass (gradient-checked in tests/value_iteration_test.cpp).
//
// Input: a map of C channels of S x S cells, egocentric: the agent in the centre cell
// (S odd), ahead along -row, and a goal g (the target category; one of `goals`). Forward:
//   R        = sum_c w_gc M_c + b_g             (a learned reward map, one set per goal)
//   Q_0^a    = K^a_R * R,   V_0 = max_a Q_0^a                       (* : 3 x 3 correlation,
//   Q_k^a    = K^a_R * R + K^a_V * V_{k-1},   V_k = max_a Q_k^a     zero outside the map)
// for k = 1..iterations, with `planes` value planes a. The policy head reads the last Q at
// the agent's cell, the 3 x 3 patch of V around it and `extras` further inputs (what the
// map does not hold, e.g. the camera's horizon), and maps them (with a learned linear
// layer) to one logit per action. With actions = 0 there is no head: the network gives
// its value map V_K only (a coarser scale's planner, whose values feed a finer one), and
// backward takes the gradient with respect to it.
//
// The maximum's gradient goes to the plane that attained it (the first on ties), as for
// max-pooling. Allocation: the buffers are sized in the constructor; forward and backward
// allocate nothing.

#include <vector>

#include <Eigen/Core>

namespace aos::plan {

struct ValueIterationShape {
  int channels = 4;     ///< C: the map's channels.
  int size = 15;        ///< S: cells along each side (odd: the agent is the centre cell).
  int planes = 8;       ///< Value planes (VIN's abstract actions).
  int iterations = 10;  ///< Value iteration steps after the first.
  int actions = 8;      ///< Logits out (0: no head, the value map only).
  int extras = 0;       ///< Inputs to the head beside the planner's (not through the map).
  int goals = 1;        ///< Reward maps' weight sets (the goal picks one).

  int head_inputs() const { return planes + 9 + extras; }
  int parameter_count() const {
    return goals * (channels + 1) + 2 * planes * 9 + actions * head_inputs() + actions;
  }
  bool operator==(const ValueIterationShape&) const = default;
};

template <class T>
class ValueIterationNetwork {
 public:
  using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  explicit ValueIterationNetwork(const ValueIterationShape& shape);

  const ValueIterationShape& shape() const { return shape_; }

  /// Logits (shape.actions) for `map` (channels x size x size, channel-major, then row,
  /// then column) and `extra` (shape.extras values; may be null when there are none) with
  /// parameters `p` (parameter_count()) for goal `goal` (0..goals-1). The returned
  /// reference stays valid until the next forward (empty without a head).
  const Vector& forward(const T* p, const T* map, const T* extra = nullptr, int goal = 0);

  /// Accumulates into `grad` (parameter_count()) the gradient of the loss whose gradient
  /// with respect to the last forward's logits is `dlogits` (null without a head) and,
  /// with `dvalues` non-null, with respect to its value map V_K (size x size); with `dmap`
  /// non-null, also writes the gradient with respect to the map. Needs that forward's state.
  void backward(const T* p, const T* dlogits, T* grad, T* dmap = nullptr, const T* dvalues = nullptr);

  /// The last forward's value map V_K (size x size, row-major), for figures and tests.
  const Vector& values() const { return V_.back(); }

  // Parameter layout (offsets into p).
  int reward_offset(int goal = 0) const { return goal * (shape_.channels + 1); }  // w_gc, then b_g
  int kernel_r_offset() const { return shape_.goals * (shape_.channels + 1); }   // planes x 9
  int kernel_v_offset() const { return kernel_r_offset() + shape_.planes * 9; }  // planes x 9
  int head_offset() const { return kernel_v_offset() + shape_.planes * 9; }      // actions x inputs, row-major
  int head_bias_offset() const { return head_offset() + shape_.actions * shape_.head_inputs(); }

 private:
  int cells() const { return shape_.size * shape_.size; }
  // out += kernel (3 x 3) correlated with in (size x size), zero outside.
  void correlate(const T* kernel, const T* in, T* out) const;
  // The adjoint of correlate: din += kernel^T * dout, dkernel += in (x) dout.
  void correlate_backward(const T* kernel, const T* in, const T* dout, T* din, T* dkernel) const;

  ValueIterationShape shape_;
  const T* map_ = nullptr;  // the last forward's input (the caller keeps it alive)
  int goal_ = 0;            // the last forward's goal
  Vector R_;
  std::vector<Vector> Q_;      // per step k (0..iterations): planes x cells
  std::vector<Vector> V_;      // per step k: cells
  std::vector<std::vector<int>> best_;  // per step k: the attaining plane of each cell
  Vector head_in_, logits_;
  Vector dR_, dV_, dV_prev_, dQ_;  // backward scratch
};

extern template class ValueIterationNetwork<float>;
extern template class ValueIterationNetwork<double>;

}  // namespace aos::plan
