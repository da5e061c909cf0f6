#include "src/plan/value_iteration.h"

#include <stdexcept>
#include <string>

namespace aos::plan {

template <class T>
ValueIterationNetwork<T>::ValueIterationNetwork(const ValueIterationShape& shape) : shape_(shape) {
  if (shape.channels < 1 || shape.size < 3 || shape.size % 2 == 0 || shape.planes < 1 || shape.iterations < 0 ||
      shape.actions < 0 || shape.extras < 0 || shape.goals < 1 || (shape.actions == 0 && shape.extras > 0)) {
    throw std::invalid_argument("ValueIterationNetwork: channels >= 1, an odd size >= 3, planes >= 1, iterations >= 0, "
                                "actions >= 0 (no extras without a head) and goals >= 1 (got size " +
                                std::to_string(shape.size) + ")");
  }
  const int n = cells(), P = shape.planes;
  R_.resize(n);
  // Q_[0] holds K_R * R (reused by every step); Q_[k + 1] is step k's Q.
  Q_.assign(static_cast<size_t>(shape.iterations) + 2, Vector(P * n));
  V_.assign(static_cast<size_t>(shape.iterations) + 1, Vector(n));
  best_.assign(static_cast<size_t>(shape.iterations) + 1, std::vector<int>(static_cast<size_t>(n)));
  head_in_.resize(shape.head_inputs());
  logits_.resize(shape.actions);
  dR_.resize(n), dV_.resize(n), dV_prev_.resize(n);
  dQ_.resize(2 * P * n);  // step k's dQ, then the running dQ of K_R * R
}

template <class T>
void ValueIterationNetwork<T>::correlate(const T* k, const T* in, T* out) const {
  const int S = shape_.size;
  for (int i = 0; i < S; ++i) {
    for (int j = 0; j < S; ++j) {
      T sum = T(0);
      for (int di = -1; di <= 1; ++di) {
        const int ii = i + di;
        if (ii < 0 || ii >= S) continue;
        for (int dj = -1; dj <= 1; ++dj) {
          const int jj = j + dj;
          if (jj < 0 || jj >= S) continue;
          sum += k[(di + 1) * 3 + (dj + 1)] * in[ii * S + jj];
        }
      }
      out[i * S + j] += sum;
    }
  }
}

template <class T>
void ValueIterationNetwork<T>::correlate_backward(const T* k, const T* in, const T* dout, T* din, T* dk) const {
  const int S = shape_.size;
  for (int i = 0; i < S; ++i) {
    for (int j = 0; j < S; ++j) {
      const T g = dout[i * S + j];
      if (g == T(0)) continue;
      for (int di = -1; di <= 1; ++di) {
        const int ii = i + di;
        if (ii < 0 || ii >= S) continue;
        for (int dj = -1; dj <= 1; ++dj) {
          const int jj = j + dj;
          if (jj < 0 || jj >= S) continue;
          const int m = (di + 1) * 3 + (dj + 1);
          if (din != nullptr) din[ii * S + jj] += k[m] * g;
          dk[m] += in[ii * S + jj] * g;
        }
      }
    }
  }
}

template <class T>
const typename ValueIterationNetwork<T>::Vector& ValueIterationNetwork<T>::forward(const T* p, const T* map,
                                                                                 const T* extra, int goal) {
  const int n = cells(), P = shape_.planes, C = shape_.channels, S = shape_.size;
  if (goal < 0 || goal >= shape_.goals) throw std::invalid_argument("ValueIterationNetwork: goal out of range");
  map_ = map;
  goal_ = goal;
  // The reward map.
  R_.setConstant(p[reward_offset(goal) + C]);
  for (int c = 0; c < C; ++c) {
    const T w = p[reward_offset(goal) + c];
    for (int i = 0; i < n; ++i) R_[i] += w * map[c * n + i];
  }
  // K_R * R, once.
  Q_[0].setZero();
  for (int a = 0; a < P; ++a) correlate(p + kernel_r_offset() + 9 * a, R_.data(), Q_[0].data() + a * n);
  for (int k = 0; k <= shape_.iterations; ++k) {
    Vector& Q = Q_[static_cast<size_t>(k) + 1];
    Q = Q_[0];
    if (k > 0) {
      const Vector& V = V_[static_cast<size_t>(k) - 1];
      for (int a = 0; a < P; ++a) correlate(p + kernel_v_offset() + 9 * a, V.data(), Q.data() + a * n);
    }
    Vector& V = V_[static_cast<size_t>(k)];
    std::vector<int>& best = best_[static_cast<size_t>(k)];
    for (int i = 0; i < n; ++i) {
      int b = 0;
      for (int a = 1; a < P; ++a) {
        if (Q[a * n + i] > Q[b * n + i]) b = a;
      }
      best[static_cast<size_t>(i)] = b;
      V[i] = Q[b * n + i];
    }
  }
  if (shape_.actions == 0) return logits_;
  // The head: Q at the agent's cell, V around it.
  const int centre = (S / 2) * S + S / 2;
  const Vector& Q = Q_.back();
  const Vector& V = V_.back();
  for (int a = 0; a < P; ++a) head_in_[a] = Q[a * n + centre];
  for (int m = 0; m < 9; ++m) head_in_[P + m] = V[centre + (m / 3 - 1) * S + (m % 3 - 1)];
  if (shape_.extras > 0 && extra == nullptr) throw std::invalid_argument("ValueIterationNetwork: extras expected");
  for (int e = 0; e < shape_.extras; ++e) head_in_[P + 9 + e] = extra[e];
  const int H = shape_.head_inputs();
  for (int o = 0; o < shape_.actions; ++o) {
    T sum = p[head_bias_offset() + o];
    for (int q = 0; q < H; ++q) sum += p[head_offset() + o * H + q] * head_in_[q];
    logits_[o] = sum;
  }
  return logits_;
}

template <class T>
void ValueIterationNetwork<T>::backward(const T* p, const T* dlogits, T* grad, T* dmap, const T* dvalues) {
  if (map_ == nullptr) throw std::logic_error("ValueIterationNetwork::backward before forward");
  const int n = cells(), P = shape_.planes, C = shape_.channels, S = shape_.size, H = shape_.head_inputs();
  const int centre = (S / 2) * S + S / 2;
  T* dQ = dQ_.data();          // step k's dQ (planes x cells)
  T* dQR = dQ_.data() + P * n;  // sum over steps of dQ: the gradient of K_R * R
  std::fill(dQR, dQR + P * n, T(0));
  // The head.
  dV_.setZero();
  std::fill(dQ, dQ + P * n, T(0));
  for (int o = 0; o < shape_.actions; ++o) {
    const T g = dlogits[o];
    grad[head_bias_offset() + o] += g;
    for (int q = 0; q < H; ++q) grad[head_offset() + o * H + q] += g * head_in_[q];
  }
  for (int q = 0; q < H && shape_.actions > 0; ++q) {
    T g = T(0);
    for (int o = 0; o < shape_.actions; ++o) g += p[head_offset() + o * H + q] * dlogits[o];
    if (q < P) dQ[q * n + centre] += g;
    else if (q < P + 9) dV_[centre + ((q - P) / 3 - 1) * S + ((q - P) % 3 - 1)] += g;
  }
  if (dvalues != nullptr) {
    for (int i = 0; i < n; ++i) dV_[i] += dvalues[i];
  }
  // Back through the steps: V_k = max_a Q_k^a, Q_k^a = K_R^a * R + K_V^a * V_{k-1}.
  for (int k = shape_.iterations; k >= 0; --k) {
    const std::vector<int>& best = best_[static_cast<size_t>(k)];
    for (int i = 0; i < n; ++i) dQ[best[static_cast<size_t>(i)] * n + i] += dV_[i];
    for (int i = 0; i < P * n; ++i) dQR[i] += dQ[i];
    dV_prev_.setZero();
    if (k > 0) {
      const Vector& V = V_[static_cast<size_t>(k) - 1];
      for (int a = 0; a < P; ++a) {
        correlate_backward(p + kernel_v_offset() + 9 * a, V.data(), dQ + a * n, dV_prev_.data(),
                           grad + kernel_v_offset() + 9 * a);
      }
    }
    dV_.swap(dV_prev_);
    std::fill(dQ, dQ + P * n, T(0));
  }
  // K_R * R, then the reward map's weights.
  dR_.setZero();
  for (int a = 0; a < P; ++a) {
    correlate_backward(p + kernel_r_offset() + 9 * a, R_.data(), dQR + a * n, dR_.data(), grad + kernel_r_offset() + 9 * a);
  }
  T dbias = T(0);
  for (int i = 0; i < n; ++i) dbias += dR_[i];
  grad[reward_offset(goal_) + C] += dbias;
  for (int c = 0; c < C; ++c) {
    T g = T(0);
    for (int i = 0; i < n; ++i) g += map_[c * n + i] * dR_[i];
    grad[reward_offset(goal_) + c] += g;
    if (dmap != nullptr) {
      const T w = p[reward_offset(goal_) + c];
      for (int i = 0; i < n; ++i) dmap[c * n + i] = w * dR_[i];
    }
  }
}

template class ValueIterationNetwork<float>;
template class ValueIterationNetwork<double>;

}  // namespace aos::plan
