// One evaluation (cost + gradient) of the detector's fitting objectives at the default
// fit's sizes: the classifier on 150,000 proposals x 52 features (hidden 64, 7 classes),
// the controller on 40,000 detections x 80 inputs (hidden 32). The fit's time is about
// (L-BFGS iterations x ~1.1) of these.
#include <benchmark/benchmark.h>

#include "solvers/detector_fits.h"
#include "src/common/random.h"

namespace {

Eigen::MatrixXd random_matrix(int rows, int cols) {
  aos::Random rng(5);
  Eigen::MatrixXd m(rows, cols);
  for (int c = 0; c < cols; ++c) {
    for (int r = 0; r < rows; ++r) m(r, c) = rng.uniform(-1.0, 1.0);
  }
  return m;
}

void BM_SoftmaxObjective(benchmark::State& state) {
  const int n = 150000;
  const Eigen::MatrixXd X = random_matrix(n, 52);
  std::vector<int> labels(n);
  for (int i = 0; i < n; ++i) labels[i] = i % 7;
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  const auto f = aos::solvers::softmax_mlp_objective(X, labels, w, 7, 64, 1e-4);
  const Eigen::VectorXd p = aos::solvers::initial_mlp_parameters(52, 64, 7, 1);
  Eigen::VectorXd g;
  for (auto _ : state) benchmark::DoNotOptimize(f(p, &g));
}
BENCHMARK(BM_SoftmaxObjective)->Unit(benchmark::kMillisecond);

void BM_HuberObjective(benchmark::State& state) {
  const int n = 40000;
  const Eigen::MatrixXd X = random_matrix(n, 80);
  const Eigen::VectorXd y = random_matrix(n, 1).col(0);
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  const auto f = aos::solvers::huber_mlp_objective(X, y, w, 32, 1e-4, 1.0);
  const Eigen::VectorXd p = aos::solvers::initial_mlp_parameters(80, 32, 1, 1);
  Eigen::VectorXd g;
  for (auto _ : state) benchmark::DoNotOptimize(f(p, &g));
}
BENCHMARK(BM_HuberObjective)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
