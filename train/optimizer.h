#pragma once
// First-order optimisers over a flat parameter array (docs/planner.md, "Optimisation"):
// Adam or RMSProp, after clipping the gradient's global L2 norm. The state is plain arrays
// so that checkpoints store it as is.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "src/common/error.h"

namespace aos::train {

struct OptimizerOptions {
  std::string method = "adam";  ///< adam | rmsprop
  double learning_rate = 3e-4;
  double beta1 = 0.9;           ///< Adam's first moment.
  double beta2 = 0.999;         ///< Adam's second moment; RMSProp's decay.
  double epsilon = 1e-8;
  double max_gradient_norm = 0.5;  ///< 0: no clipping.
};

class Optimizer {
 public:
  Optimizer(OptimizerOptions options, int parameter_count)
      : options_(std::move(options)), m_(static_cast<size_t>(parameter_count), 0.0f),
        v_(static_cast<size_t>(parameter_count), 0.0f) {
    AOS_DEMAND(options_.method == "adam" || options_.method == "rmsprop");
  }

  /// Clips `grad` in place and updates `params`; returns the gradient norm before clipping.
  double step(float* params, float* grad) {
    double norm2 = 0.0;
    const size_t n = m_.size();
    for (size_t i = 0; i < n; ++i) norm2 += static_cast<double>(grad[i]) * grad[i];
    const double norm = std::sqrt(norm2);
    const double clip = options_.max_gradient_norm;
    const float scale = clip > 0.0 && norm > clip ? static_cast<float>(clip / norm) : 1.0f;
    ++steps_;
    const float lr = static_cast<float>(options_.learning_rate), b2 = static_cast<float>(options_.beta2),
                eps = static_cast<float>(options_.epsilon);
    if (options_.method == "adam") {
      const float b1 = static_cast<float>(options_.beta1);
      const float c1 = 1.0f / (1.0f - static_cast<float>(std::pow(options_.beta1, static_cast<double>(steps_))));
      const float c2 = 1.0f / (1.0f - static_cast<float>(std::pow(options_.beta2, static_cast<double>(steps_))));
      for (size_t i = 0; i < n; ++i) {
        const float gi = grad[i] * scale;
        m_[i] = b1 * m_[i] + (1.0f - b1) * gi;
        v_[i] = b2 * v_[i] + (1.0f - b2) * gi * gi;
        params[i] -= lr * (m_[i] * c1) / (std::sqrt(v_[i] * c2) + eps);
      }
    } else {
      for (size_t i = 0; i < n; ++i) {
        const float gi = grad[i] * scale;
        v_[i] = b2 * v_[i] + (1.0f - b2) * gi * gi;
        params[i] -= lr * gi / (std::sqrt(v_[i]) + eps);
      }
    }
    return norm;
  }

  const OptimizerOptions& options() const { return options_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  // State, for checkpoints.
  std::vector<float>& first_moment() { return m_; }
  std::vector<float>& second_moment() { return v_; }
  const std::vector<float>& first_moment() const { return m_; }
  const std::vector<float>& second_moment() const { return v_; }
  std::int64_t steps() const { return steps_; }
  void set_steps(std::int64_t s) { steps_ = s; }

 private:
  OptimizerOptions options_;
  std::vector<float> m_, v_;
  std::int64_t steps_ = 0;
};

}  // namespace aos::train
