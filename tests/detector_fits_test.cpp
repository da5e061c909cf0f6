// The Ceres fits behind the detector: gradient checks (analytic against central
// differences, and Ceres' GradientChecker on the box-head residual), each with a
// deliberately wrong derivative that must fail; fits with known answers; corrupted labels.
#include <cmath>

#include <gtest/gtest.h>

#include "solvers/detector_fits.h"
#include "src/common/random.h"

namespace aos::solvers {
namespace {

Eigen::MatrixXd random_matrix(int rows, int cols, std::uint64_t seed) {
  Random rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = rng.uniform(-1.0, 1.0);
  }
  return m;
}

// Three Gaussian-ish blobs in 4-D, well separated.
void blobs(int n, std::uint64_t seed, Eigen::MatrixXd& X, std::vector<int>& labels) {
  Random rng(seed);
  X = Eigen::MatrixXd(n, 4);
  labels.resize(n);
  const double centres[3][4] = {{2, 0, 0, 1}, {-2, 1, 0, -1}, {0, -2, 2, 0}};
  for (int i = 0; i < n; ++i) {
    const int c = i % 3;
    labels[i] = c;
    for (int f = 0; f < 4; ++f) X(i, f) = centres[c][f] + rng.uniform(-0.6, 0.6);
  }
}

double accuracy(const Mlp& m, const Eigen::MatrixXd& X, const std::vector<int>& labels) {
  Eigen::VectorXf y(m.outputs()), h;
  int right = 0;
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const Eigen::VectorXf x = X.row(i).transpose().cast<float>();
    m.forward(x, y, h);
    Eigen::Index arg;
    y.maxCoeff(&arg);
    right += arg == labels[i];
  }
  return static_cast<double>(right) / X.rows();
}

TEST(DetectorFits, SoftmaxGradientMatchesFiniteDifferences) {
  Eigen::MatrixXd X;
  std::vector<int> labels;
  blobs(30, 5, X, labels);
  Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(30, 0.5, 2.0);
  for (const int hidden : {0, 6}) {
    const Objective f = softmax_mlp_objective(X, labels, w, 3, hidden, 0.01);
    const Eigen::VectorXd p = initial_mlp_parameters(4, hidden, 3, 9) + 0.01 * random_matrix(hidden ? 4 * 6 + 6 + 18 + 3 : 15, 1, 3);
    EXPECT_LT(gradient_check_error(f, p), 1e-6) << "hidden " << hidden;
  }
}

TEST(DetectorFits, HuberGradientMatchesFiniteDifferencesInBothRegimes) {
  const Eigen::MatrixXd X = random_matrix(25, 5, 7);
  // Targets far from the initial outputs put some residuals in the linear (L1) regime.
  Eigen::VectorXd y = 3.0 * random_matrix(25, 1, 8).col(0);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(25);
  for (const int hidden : {0, 4}) {
    const Objective f = huber_mlp_objective(X, y, w, hidden, 0.01, 0.5);
    const Eigen::VectorXd p = initial_mlp_parameters(5, hidden, 1, 2);
    EXPECT_LT(gradient_check_error(f, p), 1e-6) << "hidden " << hidden;
  }
}

TEST(DetectorFits, AWrongGradientFailsTheCheck) {
  Eigen::MatrixXd X;
  std::vector<int> labels;
  blobs(30, 5, X, labels);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(30);
  const Objective right = softmax_mlp_objective(X, labels, w, 3, 6, 0.01);
  // The same objective with one gradient entry scaled by 1.05: the check must catch it.
  const Objective wrong = [&](const Eigen::VectorXd& p, Eigen::VectorXd* g) {
    const double v = right(p, g);
    if (g) (*g)(7) *= 1.05;
    return v;
  };
  const Eigen::VectorXd p = initial_mlp_parameters(4, 6, 3, 9);
  EXPECT_LT(gradient_check_error(right, p), 1e-6);
  EXPECT_GT(gradient_check_error(wrong, p), 1e-4);
}

TEST(DetectorFits, CeresGradientCheckerAcceptsTheBoxResidualAndRejectsACorruptOne) {
  const Eigen::VectorXd x = random_matrix(6, 1, 11).col(0);
  const Eigen::VectorXd y = random_matrix(3, 1, 12).col(0);
  const Eigen::MatrixXd W = random_matrix(3, 6, 13);
  EXPECT_TRUE(check_huber_linear_jacobian(x, y, W, false));
  EXPECT_FALSE(check_huber_linear_jacobian(x, y, W, true));
}

TEST(DetectorFits, SoftmaxSeparatesSeparableClassesLinearAndHidden) {
  Eigen::MatrixXd X, Xt;
  std::vector<int> labels, test_labels;
  blobs(300, 1, X, labels);
  blobs(300, 2, Xt, test_labels);
  for (const int hidden : {0, 16}) {
    Mlp m;
    const FitSummary s = fit_softmax_mlp(X, labels, Eigen::VectorXd::Ones(300), 3, {hidden, 1e-4, 200, 3}, &m);
    EXPECT_TRUE(s.usable);
    EXPECT_LT(s.final_cost, 0.05 * s.initial_cost);
    EXPECT_EQ(accuracy(m, Xt, test_labels), 1.0) << "hidden " << hidden;
  }
}

TEST(DetectorFits, CorruptedLabelsMeasurablyHurt) {
  // Overlapping blobs: accuracy is high but not perfect, and flipping 40% of the training
  // labels to one class drags it down on clean held-out data.
  Random rng(4);
  auto make = [&](int n, Eigen::MatrixXd& X, std::vector<int>& l) {
    X = Eigen::MatrixXd(n, 2);
    l.resize(n);
    for (int i = 0; i < n; ++i) {
      l[i] = i % 2;
      X(i, 0) = (l[i] ? 1.0 : -1.0) + rng.uniform(-1.5, 1.5);
      X(i, 1) = rng.uniform(-1.0, 1.0);
    }
  };
  Eigen::MatrixXd X, Xt;
  std::vector<int> l, lt;
  make(400, X, l);
  make(400, Xt, lt);
  Mlp clean, corrupt;
  fit_softmax_mlp(X, l, Eigen::VectorXd::Ones(400), 2, {0, 1e-4, 200, 1}, &clean);
  std::vector<int> bad = l;
  for (size_t i = 0; i < bad.size(); ++i) {
    if (i % 5 < 2) bad[i] = 1;
  }
  fit_softmax_mlp(X, bad, Eigen::VectorXd::Ones(400), 2, {0, 1e-4, 200, 1}, &corrupt);
  const double a_clean = accuracy(clean, Xt, lt), a_corrupt = accuracy(corrupt, Xt, lt);
  EXPECT_GT(a_clean, 0.75);
  EXPECT_LT(a_corrupt, a_clean - 0.05);
}

TEST(DetectorFits, HuberLinearRecoversAKnownResidualDespiteOutliers) {
  // y = W x exactly for 95% of the samples; 5% are gross outliers. Huber recovers W (its
  // bias from the outliers scales with delta).
  const int n = 400;
  Eigen::MatrixXd X = random_matrix(n, 4, 21);
  X.col(0).setOnes();
  Eigen::MatrixXd W_true(2, 4);
  W_true << 0.5, 2.0, -1.0, 0.25, -0.3, 0.0, 1.5, -2.0;
  Eigen::MatrixXd Y = X * W_true.transpose();
  for (int i = 0; i < n; i += 20) Y.row(i) += Eigen::RowVector2d(40.0, -40.0);
  Eigen::MatrixXd W;
  const FitSummary s = fit_huber_linear(X, Y, {0.1, 0.0, 50}, &W);
  EXPECT_TRUE(s.usable);
  EXPECT_LT((W - W_true).cwiseAbs().maxCoeff(), 0.02);
  // Least squares (a huge delta) is dragged off by the outliers.
  Eigen::MatrixXd W_ls;
  fit_huber_linear(X, Y, {1e6, 0.0, 50}, &W_ls);
  EXPECT_GT((W_ls - W_true).cwiseAbs().maxCoeff(), 0.5);
}

TEST(DetectorFits, HuberMlpFitsASmoothTarget) {
  const int n = 300;
  const Eigen::MatrixXd X = random_matrix(n, 2, 31);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = 0.5 * X(i, 0) - 0.25 * X(i, 1) * X(i, 1);
  Mlp m;
  const FitSummary s = fit_huber_mlp(X, y, Eigen::VectorXd::Ones(n), {16, 1e-5, 1.0, 300, 4}, &m);
  EXPECT_TRUE(s.usable);
  Eigen::VectorXf out(1), h;
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXf x = X.row(i).transpose().cast<float>();
    m.forward(x, out, h);
    worst = std::max(worst, std::abs(out(0) - y(i)));
  }
  EXPECT_LT(worst, 0.05);
}

TEST(DetectorFits, BadInputIsRejected) {
  Mlp m;
  const Eigen::MatrixXd X = random_matrix(4, 2, 1);
  EXPECT_THROW(fit_softmax_mlp(X, {0, 1, 2, 3}, Eigen::VectorXd::Ones(4), 3, {}, &m), std::invalid_argument);
  EXPECT_THROW(fit_softmax_mlp(X, {0, 1}, Eigen::VectorXd::Ones(4), 3, {}, &m), std::invalid_argument);
  EXPECT_THROW(fit_huber_mlp(X, Eigen::VectorXd::Ones(4), Eigen::VectorXd::Zero(4), {}, &m), std::invalid_argument);
}

}  // namespace
}  // namespace aos::solvers
