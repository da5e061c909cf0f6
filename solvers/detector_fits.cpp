#include "solvers/detector_fits.h"

#include <cmath>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>

#include "src/common/random.h"
#include "src/common/stop_signal.h"

namespace aos::solvers {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct MlpShape {
  int inputs, hidden, outputs;
  int w1() const { return hidden * inputs; }
  int count() const { return hidden > 0 ? w1() + hidden + outputs * hidden + outputs : outputs * inputs + outputs; }
};

// Views of the packed parameters (w1 row-major, b1, w2 row-major, b2).
struct MlpView {
  Eigen::Map<const RowMatrix> w1, w2;
  Eigen::Map<const Eigen::VectorXd> b1, b2;
  MlpView(const double* p, const MlpShape& s)
      : w1(p, s.hidden, s.inputs),
        w2(p + (s.hidden > 0 ? s.w1() + s.hidden : 0), s.outputs, s.hidden > 0 ? s.hidden : s.inputs),
        b1(p + s.w1(), s.hidden),
        b2(p + (s.hidden > 0 ? s.w1() + s.hidden + s.outputs * s.hidden : s.outputs * s.inputs), s.outputs) {}
};
struct MlpGradient {
  Eigen::Map<RowMatrix> w1, w2;
  Eigen::Map<Eigen::VectorXd> b1, b2;
  MlpGradient(double* p, const MlpShape& s)
      : w1(p, s.hidden, s.inputs),
        w2(p + (s.hidden > 0 ? s.w1() + s.hidden : 0), s.outputs, s.hidden > 0 ? s.hidden : s.inputs),
        b1(p + s.w1(), s.hidden),
        b2(p + (s.hidden > 0 ? s.w1() + s.hidden + s.outputs * s.hidden : s.outputs * s.inputs), s.outputs) {}
};

// Buffers of one objective, reused across evaluations: fresh ~100 MB temporaries per
// evaluation cost more in page faults than the products themselves.
struct Scratch {
  Eigen::MatrixXd Z1, A, Z, dZ, dZ1;
};

// Forward pass: the output layer's inputs A (n x h, or X itself) and the outputs Z (n x c).
void forward(const Eigen::MatrixXd& X, const MlpView& m, const MlpShape& s, Eigen::MatrixXd& Z1, Eigen::MatrixXd& A,
             Eigen::MatrixXd& Z) {
  if (s.hidden > 0) {
    Z1.noalias() = X * m.w1.transpose();
    Z1.rowwise() += m.b1.transpose();
    A.resize(Z1.rows(), Z1.cols());
    A.array() = Z1.array().max(0.0);
    Z.noalias() = A * m.w2.transpose();
  } else {
    Z.noalias() = X * m.w2.transpose();
  }
  Z.rowwise() += m.b2.transpose();
}

// Backward from dL/dZ (n x c) to the packed gradient (L2 added by the caller).
void backward(const Eigen::MatrixXd& X, const MlpView& m, const MlpShape& s, const Eigen::MatrixXd& Z1,
              const Eigen::MatrixXd& A, const Eigen::MatrixXd& dZ, Eigen::MatrixXd& dZ1, double* gradient) {
  MlpGradient g(gradient, s);
  g.b2 = dZ.colwise().sum().transpose();
  if (s.hidden > 0) {
    g.w2.noalias() = dZ.transpose() * A;
    dZ1.noalias() = dZ * m.w2;
    dZ1.array() *= (Z1.array() > 0.0).cast<double>();
    g.w1.noalias() = dZ1.transpose() * X;
    g.b1 = dZ1.colwise().sum().transpose();
  } else {
    g.w2.noalias() = dZ.transpose() * X;
  }
}

double l2_term(const MlpView& m, const MlpShape& s, double l2, double* gradient) {
  double cost = 0.5 * l2 * m.w2.squaredNorm();
  if (s.hidden > 0) cost += 0.5 * l2 * m.w1.squaredNorm();
  if (gradient) {
    MlpGradient g(gradient, s);
    g.w2 += l2 * m.w2;
    if (s.hidden > 0) g.w1 += l2 * m.w1;
  }
  return cost;
}

class ObjectiveFunction final : public ceres::FirstOrderFunction {
 public:
  ObjectiveFunction(Objective f, int n) : f_(std::move(f)), n_(n) {}
  bool Evaluate(const double* parameters, double* cost, double* gradient) const override {
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(parameters, n_);
    Eigen::VectorXd g;
    *cost = f_(x, gradient ? &g : nullptr);
    if (gradient) Eigen::Map<Eigen::VectorXd>(gradient, n_) = g;
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return n_; }

 private:
  Objective f_;
  int n_;
};

// A stop request (SIGTERM) ends a fit at its next iteration; the caller's checkpoint is
// the stage before it (docs/reliability.md), so the fit itself is not kept.
class StopCallback : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return aos::stop_requested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

void throw_if_stopped() {
  if (aos::stop_requested()) {
    throw aos::StopRequested("stopped by a signal during a fit; the fit's checkpoint (the stages before it) holds the run: "
                             "continue with --resume");
  }
}

FitSummary minimise(const Objective& f, Eigen::VectorXd& x, int max_iterations) {
  ceres::GradientProblem problem(new ObjectiveFunction(f, static_cast<int>(x.size())));
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = ceres::LBFGS;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = 1e-9;
  options.gradient_tolerance = 1e-8;
  options.parameter_tolerance = 1e-10;
  options.logging_type = ceres::SILENT;
  StopCallback stop;
  options.callbacks.push_back(&stop);
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, x.data(), &summary);
  throw_if_stopped();
  FitSummary out;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.termination = ceres::TerminationTypeToString(summary.termination_type);
  out.message = summary.message;
  out.usable = x.allFinite() && std::isfinite(summary.final_cost) && summary.final_cost <= summary.initial_cost;
  return out;
}

double normal(Random& rng) {
  const double u1 = std::max(1e-300, rng.uniform()), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

void check_rows(const Eigen::MatrixXd& X, Eigen::Index n, const Eigen::VectorXd& weights) {
  if (X.rows() != n || weights.size() != n) throw std::invalid_argument("fit: X, targets and weights differ in rows");
  if (n == 0) throw std::invalid_argument("fit: no samples");
  if (!(weights.sum() > 0)) throw std::invalid_argument("fit: weights sum to zero");
}

}  // namespace

Eigen::VectorXd initial_mlp_parameters(int inputs, int hidden, int outputs, std::uint64_t seed) {
  const MlpShape s{inputs, hidden, outputs};
  Eigen::VectorXd p = Eigen::VectorXd::Zero(s.count());
  Random rng(mix_seed(seed, 0x1417));
  if (hidden > 0) {
    for (int i = 0; i < s.w1(); ++i) p(i) = normal(rng) * std::sqrt(2.0 / inputs);
    for (int i = 0; i < outputs * hidden; ++i) p(s.w1() + hidden + i) = normal(rng) * std::sqrt(1.0 / hidden);
  } else {
    for (int i = 0; i < outputs * inputs; ++i) p(i) = normal(rng) * std::sqrt(1.0 / inputs);
  }
  return p;
}

Mlp mlp_from_parameters(const Eigen::VectorXd& params, int inputs, int hidden, int outputs) {
  const MlpShape s{inputs, hidden, outputs};
  if (params.size() != s.count()) throw std::invalid_argument("mlp_from_parameters: wrong parameter count");
  const MlpView v(params.data(), s);
  Mlp m = Mlp::zeros(inputs, hidden, outputs);
  if (hidden > 0) {
    m.w1 = v.w1.cast<float>();
    m.b1 = v.b1.cast<float>();
  }
  m.w2 = v.w2.cast<float>();
  m.b2 = v.b2.cast<float>();
  return m;
}

Objective softmax_mlp_objective(const Eigen::MatrixXd& X, const std::vector<int>& labels, const Eigen::VectorXd& weights,
                                int classes, int hidden, double l2) {
  const MlpShape s{static_cast<int>(X.cols()), hidden, classes};
  const double wsum = weights.sum();
  auto scratch = std::make_shared<Scratch>();
  return [&X, &labels, &weights, s, wsum, l2, scratch](const Eigen::VectorXd& p, Eigen::VectorXd* gradient) {
    const MlpView m(p.data(), s);
    Eigen::MatrixXd &Z1 = scratch->Z1, &A = scratch->A, &Z = scratch->Z, &dZ = scratch->dZ;
    forward(X, m, s, Z1, A, Z);
    // dZ = (softmax(Z) - onehot) * w_i / sum w.
    const Eigen::VectorXd mx = Z.rowwise().maxCoeff();
    dZ.resize(Z.rows(), Z.cols());
    dZ.array() = (Z.colwise() - mx).array().exp();
    const Eigen::VectorXd sums = dZ.rowwise().sum();
    double cost = 0.0;
    for (Eigen::Index i = 0; i < Z.rows(); ++i) {
      const int y = labels[static_cast<size_t>(i)];
      cost += weights(i) * (std::log(sums(i)) + mx(i) - Z(i, y));
      dZ.row(i) *= weights(i) / (wsum * sums(i));
      dZ(i, y) -= weights(i) / wsum;
    }
    cost /= wsum;
    if (gradient) {
      gradient->setZero(s.count());
      backward(X, m, s, Z1, A, dZ, scratch->dZ1, gradient->data());
    }
    return cost + l2_term(m, s, l2, gradient ? gradient->data() : nullptr);
  };
}

Objective huber_mlp_objective(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& weights,
                              int hidden, double l2, double delta) {
  const MlpShape s{static_cast<int>(X.cols()), hidden, 1};
  const double wsum = weights.sum();
  auto loss = std::make_shared<ceres::HuberLoss>(delta);
  auto scratch = std::make_shared<Scratch>();
  return [&X, &y, &weights, s, wsum, l2, loss, scratch](const Eigen::VectorXd& p, Eigen::VectorXd* gradient) {
    const MlpView m(p.data(), s);
    Eigen::MatrixXd &Z1 = scratch->Z1, &A = scratch->A, &Z = scratch->Z, &dZ = scratch->dZ;
    forward(X, m, s, Z1, A, Z);
    double cost = 0.0;
    dZ.resize(Z.rows(), 1);
    for (Eigen::Index i = 0; i < Z.rows(); ++i) {
      const double r = Z(i, 0) - y(i);
      double rho[3];
      loss->Evaluate(r * r, rho);  // smooth-L1: 0.5 * rho(r^2)
      cost += weights(i) * 0.5 * rho[0];
      dZ(i, 0) = weights(i) * rho[1] * r / wsum;
    }
    cost /= wsum;
    if (gradient) {
      gradient->setZero(s.count());
      backward(X, m, s, Z1, A, dZ, scratch->dZ1, gradient->data());
    }
    return cost + l2_term(m, s, l2, gradient ? gradient->data() : nullptr);
  };
}

FitSummary fit_softmax_mlp(const Eigen::MatrixXd& X, const std::vector<int>& labels, const Eigen::VectorXd& weights,
                           int classes, const SoftmaxFitOptions& options, Mlp* out) {
  check_rows(X, static_cast<Eigen::Index>(labels.size()), weights);
  for (const int l : labels) {
    if (l < 0 || l >= classes) throw std::invalid_argument("fit_softmax_mlp: label out of range");
  }
  const int d = static_cast<int>(X.cols());
  Eigen::VectorXd p = initial_mlp_parameters(d, options.hidden, classes, options.seed);
  const FitSummary summary =
      minimise(softmax_mlp_objective(X, labels, weights, classes, options.hidden, options.l2), p, options.max_iterations);
  *out = mlp_from_parameters(p, d, options.hidden, classes);
  return summary;
}

FitSummary fit_huber_mlp(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& weights,
                         const HuberMlpFitOptions& options, Mlp* out) {
  check_rows(X, y.size(), weights);
  const int d = static_cast<int>(X.cols());
  Eigen::VectorXd p = initial_mlp_parameters(d, options.hidden, 1, options.seed);
  const FitSummary summary = minimise(huber_mlp_objective(X, y, weights, options.hidden, options.l2, options.delta), p,
                                      options.max_iterations);
  *out = mlp_from_parameters(p, d, options.hidden, 1);
  return summary;
}

namespace {

// One output j of one sample: r = w_j . x - y_j, with its analytic Jacobian dr/dw_j = x.
class LinearResidual final : public ceres::CostFunction {
 public:
  LinearResidual(const double* x, int d, double y, bool corrupt) : x_(x), d_(d), y_(y), corrupt_(corrupt) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(d);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    double r = -y_;
    for (int m = 0; m < d_; ++m) r += parameters[0][m] * x_[m];
    residuals[0] = r;
    if (jacobians && jacobians[0]) {
      for (int m = 0; m < d_; ++m) jacobians[0][m] = x_[m];
      if (corrupt_) jacobians[0][d_ - 1] *= 1.01;  // deliberately wrong, for the checker's test
    }
    return true;
  }

 private:
  const double* x_;
  int d_;
  double y_;
  bool corrupt_;
};

// sqrt(l2) * w_j without its constant column.
class RidgeResidual final : public ceres::CostFunction {
 public:
  RidgeResidual(int d, double l2) : d_(d), scale_(std::sqrt(l2)) {
    set_num_residuals(d - 1);
    mutable_parameter_block_sizes()->push_back(d);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    for (int m = 1; m < d_; ++m) residuals[m - 1] = scale_ * parameters[0][m];
    if (jacobians && jacobians[0]) {
      for (int r = 0; r < d_ - 1; ++r) {
        for (int m = 0; m < d_; ++m) jacobians[0][r * d_ + m] = m == r + 1 ? scale_ : 0.0;
      }
    }
    return true;
  }

 private:
  int d_;
  double scale_;
};

}  // namespace

FitSummary fit_huber_linear(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const HuberLinearFitOptions& options,
                            Eigen::MatrixXd* W) {
  if (X.rows() != Y.rows() || X.rows() == 0) throw std::invalid_argument("fit_huber_linear: X and Y differ in rows");
  const int d = static_cast<int>(X.cols()), k = static_cast<int>(Y.cols());
  const RowMatrix Xr = X;  // each sample's inputs contiguous
  RowMatrix w = RowMatrix::Zero(k, d);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.delta);  // smooth-L1 for delta = 1
  for (int j = 0; j < k; ++j) {
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      problem.AddResidualBlock(new LinearResidual(Xr.row(i).data(), d, Y(i, j), false), &huber, w.row(j).data());
    }
    if (options.l2 > 0 && d > 1) problem.AddResidualBlock(new RidgeResidual(d, options.l2), nullptr, w.row(j).data());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  StopCallback stop;
  solver.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  throw_if_stopped();
  *W = w;
  FitSummary out;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost / static_cast<double>(X.rows());
  out.final_cost = summary.final_cost / static_cast<double>(X.rows());
  out.termination = ceres::TerminationTypeToString(summary.termination_type);
  out.message = summary.message;
  out.usable = W->allFinite() && summary.IsSolutionUsable();
  return out;
}

double gradient_check_error(const Objective& f, const Eigen::VectorXd& x, double h) {
  Eigen::VectorXd g;
  f(x, &g);
  double worst = 0.0;
  Eigen::VectorXd xp = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    xp(i) = x(i) + h;
    const double fp = f(xp, nullptr);
    xp(i) = x(i) - h;
    const double fm = f(xp, nullptr);
    xp(i) = x(i);
    const double fd = (fp - fm) / (2 * h);
    worst = std::max(worst, std::abs(g(i) - fd) / std::max(1.0, std::abs(fd)));
  }
  return worst;
}

bool check_huber_linear_jacobian(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::MatrixXd& W,
                                 bool corrupt) {
  const int d = static_cast<int>(x.size());
  bool ok = true;
  for (int j = 0; j < y.size(); ++j) {
    LinearResidual cost(x.data(), d, y(j), corrupt);
    ceres::NumericDiffOptions numeric;
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(&cost, no_manifolds, numeric);
    Eigen::VectorXd row = W.row(j).transpose();
    const double* parameters[] = {row.data()};
    ceres::GradientChecker::ProbeResults results;
    ok = checker.Probe(parameters, 1e-6, &results) && ok;
  }
  return ok;
}

}  // namespace aos::solvers
