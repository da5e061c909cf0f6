#pragma once
// CMP's two-scale, goal-conditioned planner (Gupta et al. 2017, "Cognitive Mapping and
// Planning"; docs/baselines.md, "CMP"): a coarse value iteration network over a wide map
// whose value map, upsampled, is one more channel of the fine network's map; the fine
// network's head gives the action logits. Both reward maps are conditioned on the goal
// (the target category): each category has its own reward weights, as CMP's goal enters
// its planner. Gradient-checked in tests/value_iteration_test.cpp.
//
//   V_coarse = VIN_coarse(M_coarse; goal)                      (values only, no head)
//   U        = bilinear(V_coarse) at the fine cells' centres   (the same egocentric frame)
//   [logits; v] = VIN_fine([M_fine; U]; goal, extras)
//
// The head's last output is the critic's value v (A2C after imitation); the policy reads
// the first `actions`.
//
// Allocation: everything in the constructor; forward and backward allocate nothing.

#include <vector>

#include <Eigen/Core>

#include "src/plan/value_iteration.h"

namespace aos::plan {

struct CmpNetworkShape {
  int channels = 5;        ///< Each scale's map channels (egocentric_map.h).
  int fine_size = 15;      ///< Fine crop cells a side (odd).
  int coarse_size = 15;    ///< Coarse crop cells a side (odd).
  int scale = 4;           ///< Fine cells along a coarse cell.
  int planes = 8;
  int iterations = 10;     ///< Of each scale.
  int actions = 8;         ///< Logits; the head has one output more, the value.
  int extras = 13;
  int goals = 6;

  ValueIterationShape coarse() const;
  ValueIterationShape fine() const;
  int parameter_count() const { return coarse().parameter_count() + fine().parameter_count(); }
  bool operator==(const CmpNetworkShape&) const = default;
};

template <class T>
class CmpNetwork {
 public:
  using Vector = typename ValueIterationNetwork<T>::Vector;

  explicit CmpNetwork(const CmpNetworkShape& shape);
  const CmpNetworkShape& shape() const { return shape_; }

  /// Logits (actions), then the value, for the fine map (channels x fine_size^2), the coarse map (channels x
  /// coarse_size^2), the extras and the goal. Parameters: the coarse network's, then the
  /// fine one's. The maps must stay alive until backward.
  const Vector& forward(const T* p, const T* fine_map, const T* coarse_map, const T* extra, int goal);
  /// Accumulates the gradient of the loss whose gradient with respect to the last
  /// forward's outputs (actions + 1: the logits, then the value) is `doutputs`.
  void backward(const T* p, const T* doutputs, T* grad);

  /// The upsampled coarse values the fine network saw (fine_size^2), for tests and figures.
  const T* coarse_values_at_fine() const { return fine_in_.data() + shape_.channels * fine_cells(); }
  const ValueIterationNetwork<T>& coarse() const { return coarse_; }
  const ValueIterationNetwork<T>& fine() const { return fine_; }

 private:
  int fine_cells() const { return shape_.fine_size * shape_.fine_size; }

  CmpNetworkShape shape_;
  ValueIterationNetwork<T> coarse_, fine_;
  // Bilinear weights: fine cell i reads coarse cells up_index_[4i..4i+3] with up_weight_.
  std::vector<int> up_index_;
  std::vector<T> up_weight_;
  Vector fine_in_, dfine_in_, dcoarse_values_;
};

extern template class CmpNetwork<float>;
extern template class CmpNetwork<double>;

}  // namespace aos::plan
