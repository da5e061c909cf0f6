#pragma once
// The Ceres fits behind the learned detector and stop controller (docs/detector.md,
// "Fitting"). Plain matrices in, parameters and a summary out: nothing here knows about
// images. Ceres stays inside solvers/ (no Ceres type in this header).
//  - fit_softmax_mlp: softmax cross-entropy with L2 on a perceptron (linear or one hidden
//    ReLU layer), per-sample weights (class balance), Ceres GradientProblemSolver (L-BFGS).
//  - fit_huber_mlp: smooth-L1 regression (ceres::HuberLoss) of one output of a perceptron,
//    the paper's stop controller, Ceres GradientProblemSolver (L-BFGS).
//  - fit_huber_linear: smooth-L1 (ceres::HuberLoss) linear regression of several outputs,
//    the box heads, as a ceres::Problem solved by Levenberg-Marquardt.
// Every fit is single-threaded and deterministic: the same data gives the same bits.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "src/common/mlp.h"

namespace aos::solvers {

/// What a fit did (Ceres' summary, trimmed).
struct FitSummary {
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  std::string termination;  ///< CONVERGENCE, NO_CONVERGENCE (iteration limit) or FAILURE.
  std::string message;      ///< Ceres' explanation.
  bool usable = false;      ///< Parameters finite and the cost not worse than at the start.
};

struct SoftmaxFitOptions {
  int hidden = 64;            ///< 0: a linear head.
  double l2 = 1e-4;           ///< 0.5 * l2 * |W|^2 (weights, not biases).
  int max_iterations = 300;
  std::uint64_t seed = 1;     ///< Initial weights.
};

/// Fits `classes` logits of features X (n x d, one sample a row) to `labels` (0..classes-1)
/// minimising sum_i w_i * -log softmax_i[label_i] / sum_i w_i + L2. @throws
/// std::invalid_argument on inconsistent sizes or labels out of range.
FitSummary fit_softmax_mlp(const Eigen::MatrixXd& X, const std::vector<int>& labels, const Eigen::VectorXd& weights,
                           int classes, const SoftmaxFitOptions& options, Mlp* out);

struct HuberMlpFitOptions {
  int hidden = 32;
  double l2 = 1e-4;
  double delta = 1.0;         ///< HuberLoss(delta): smooth-L1 with delta = 1 (Girshick).
  int max_iterations = 300;
  std::uint64_t seed = 1;
};

/// Fits one output to y minimising sum_i w_i * 0.5 * rho((f(x_i) - y_i)^2) / sum_i w_i + L2,
/// rho = ceres::HuberLoss(delta).
FitSummary fit_huber_mlp(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& weights,
                         const HuberMlpFitOptions& options, Mlp* out);

struct HuberLinearFitOptions {
  double delta = 1.0;
  double l2 = 1e-3;           ///< On every weight except column 0 (the constant input).
  int max_iterations = 50;
};

/// Fits W (k x d) so that W * x_i ~ y_i (Y: n x k), each output's residual under
/// ceres::HuberLoss(delta), plus 0.5 * l2 * |W without column 0|^2. X's column 0 should
/// be the constant 1. Templated sizes: d <= 16, k <= 8.
FitSummary fit_huber_linear(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const HuberLinearFitOptions& options,
                            Eigen::MatrixXd* W);

// --- Pieces exposed for gradient checks (tests/detector_fits_test.cpp) ----------------

/// f(params) and, if `gradient` is not null, its gradient.
using Objective = std::function<double(const Eigen::VectorXd& params, Eigen::VectorXd* gradient)>;

Objective softmax_mlp_objective(const Eigen::MatrixXd& X, const std::vector<int>& labels, const Eigen::VectorXd& weights,
                                int classes, int hidden, double l2);
Objective huber_mlp_objective(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& weights,
                              int hidden, double l2, double delta);
/// He-initialised parameters in Mlp's packing (w1, b1, w2, b2).
Eigen::VectorXd initial_mlp_parameters(int inputs, int hidden, int outputs, std::uint64_t seed);
Mlp mlp_from_parameters(const Eigen::VectorXd& params, int inputs, int hidden, int outputs);

/// Largest |analytic - central difference| / max(1, |central difference|) over all
/// coordinates, steps h.
double gradient_check_error(const Objective& f, const Eigen::VectorXd& x, double h = 1e-6);

/// Ceres' GradientChecker on the box-head residual (one sample, d inputs, k outputs) at
/// W; `corrupt` adds a deliberate error to the analytic Jacobian. Returns true if
/// Ceres accepts the Jacobian at relative precision 1e-6.
bool check_huber_linear_jacobian(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::MatrixXd& W,
                                 bool corrupt);

}  // namespace aos::solvers
