#pragma once
// The A2C loss of one step (paper Eq. 4-7; docs/planner.md, "A2C"), with its gradient:
//   L = -A * log pi(a | s) - alpha * H(pi(. | s)) + beta * (R - V(s))^2
// The advantage A = R - V is a constant (no gradient through it into V), as in A2C.

#include <algorithm>
#include <cmath>

namespace aos::train {

template <typename T>
struct A2cStepLoss {
  T policy = 0, entropy = 0, value = 0;  ///< -A log pi(a), H(pi), (R - V)^2.
};

/// Writes scale * dL/dlogits (n values) and scale * dL/dV; returns the loss terms.
/// `probabilities` receives softmax(logits).
template <typename T>
A2cStepLoss<T> a2c_step_loss(const T* logits, int n, int taken, T advantage, T ret, T value, T alpha, T beta, T scale,
                             T* probabilities, T* dlogits, T* dvalue) {
  T m = logits[0];
  for (int a = 1; a < n; ++a) m = std::max(m, logits[a]);
  T sum = 0;
  for (int a = 0; a < n; ++a) sum += (probabilities[a] = std::exp(logits[a] - m));
  A2cStepLoss<T> out;
  for (int a = 0; a < n; ++a) {
    probabilities[a] /= sum;
    out.entropy -= probabilities[a] * std::log(std::max(probabilities[a], T(1e-30)));
  }
  for (int a = 0; a < n; ++a) {
    const T p = probabilities[a];
    const T log_p = std::log(std::max(p, T(1e-30)));
    const T policy = -advantage * ((a == taken ? T(1) : T(0)) - p);
    const T entropy = alpha * p * (log_p + out.entropy);  // d(-alpha H) / dz_a
    dlogits[a] = scale * (policy + entropy);
  }
  *dvalue = scale * T(2) * beta * (value - ret);
  out.policy = -advantage * std::log(std::max(probabilities[taken], T(1e-30)));
  out.value = (ret - value) * (ret - value);
  return out;
}

}  // namespace aos::train
