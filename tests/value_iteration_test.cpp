// CMP's value iteration network (src/plan/value_iteration.h): an analytic value map, the
// gradient against central finite differences for every parameter and map cell, and bad
// shapes.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "src/plan/value_iteration.h"

namespace aos::plan {
namespace {

// Kernels that make value iteration the Bellman backup of a grid walker: plane a moves to
// one of the four neighbours, with discount gamma; the reward is R itself.
std::vector<double> walker_parameters(const ValueIterationNetwork<double>& net, double gamma) {
  const ValueIterationShape& s = net.shape();
  std::vector<double> p(static_cast<size_t>(s.parameter_count()), 0.0);
  p[static_cast<size_t>(net.reward_offset())] = 1.0;  // R = M_0
  const int neighbour[4] = {1, 3, 5, 7};               // up, left, right, down in the 3 x 3 kernel
  for (int a = 0; a < s.planes; ++a) {
    p[static_cast<size_t>(net.kernel_r_offset() + 9 * a + 4)] = 1.0;
    p[static_cast<size_t>(net.kernel_v_offset() + 9 * a + neighbour[a % 4])] = gamma;
  }
  return p;
}

TEST(ValueIteration, AGoalCellGivesTheDiscountedDistanceField) {
  ValueIterationShape shape;
  shape.channels = 1, shape.size = 9, shape.planes = 4, shape.iterations = 80, shape.actions = 1;
  ValueIterationNetwork<double> net(shape);
  const double gamma = 0.5;
  const std::vector<double> p = walker_parameters(net, gamma);
  std::vector<double> map(81, 0.0);
  const int gi = 2, gj = 6;
  map[gi * 9 + gj] = 1.0;
  net.forward(p.data(), map.data());
  // Reach the goal in d steps, then bounce to a neighbour and back: gamma^d / (1 - gamma^2).
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      const int d = std::abs(i - gi) + std::abs(j - gj);
      EXPECT_NEAR(net.values()[i * 9 + j], std::pow(gamma, d) / (1.0 - gamma * gamma), 1e-12) << i << " " << j;
    }
  }
}

TEST(ValueIteration, GradientMatchesFiniteDifferences) {
  ValueIterationShape shape;
  shape.channels = 3, shape.size = 7, shape.planes = 5, shape.iterations = 6, shape.actions = 4, shape.extras = 2;
  ValueIterationNetwork<double> net(shape);
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 0.5);
  std::vector<double> p(static_cast<size_t>(shape.parameter_count())), map(3 * 49), dlogits(4), extra{0.3, -1.2};
  for (double& x : p) x = normal(rng);
  for (double& x : map) x = normal(rng);
  for (double& x : dlogits) x = normal(rng);
  auto loss = [&](const std::vector<double>& params, const std::vector<double>& m) {
    const auto& z = net.forward(params.data(), m.data(), extra.data());
    double l = 0.0;
    for (int o = 0; o < 4; ++o) l += dlogits[static_cast<size_t>(o)] * z[o];
    return l;
  };
  loss(p, map);
  std::vector<double> grad(p.size(), 0.0), dmap(map.size(), 0.0);
  net.backward(p.data(), dlogits.data(), grad.data(), dmap.data());
  const double h = 1e-6;
  int checked = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    std::vector<double> plus = p, minus = p;
    plus[i] += h, minus[i] -= h;
    const double numeric = (loss(plus, map) - loss(minus, map)) / (2 * h);
    EXPECT_NEAR(grad[i], numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << "parameter " << i;
    ++checked;
  }
  for (size_t i = 0; i < map.size(); ++i) {
    std::vector<double> plus = map, minus = map;
    plus[i] += h, minus[i] -= h;
    const double numeric = (loss(p, plus) - loss(p, minus)) / (2 * h);
    EXPECT_NEAR(dmap[i], numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << "map cell " << i;
  }
  EXPECT_EQ(checked, shape.parameter_count());
  // backward accumulates: a second call doubles the parameter gradient.
  loss(p, map);
  std::vector<double> twice = grad;
  net.backward(p.data(), dlogits.data(), twice.data());
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(twice[i], 2 * grad[i], 1e-12);
}

TEST(ValueIteration, FloatAgreesWithDouble) {
  ValueIterationShape shape;
  ValueIterationNetwork<float> f(shape);
  ValueIterationNetwork<double> d(shape);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<double> p(static_cast<size_t>(shape.parameter_count())), map(static_cast<size_t>(shape.channels * 225));
  for (double& x : p) x = u(rng);
  for (double& x : map) x = u(rng);
  const std::vector<float> pf(p.begin(), p.end()), mapf(map.begin(), map.end());
  const auto& zf = f.forward(pf.data(), mapf.data());
  const auto& zd = d.forward(p.data(), map.data());
  for (int o = 0; o < shape.actions; ++o) EXPECT_NEAR(zf[o], zd[o], 1e-4) << o;
}

TEST(ValueIteration, BadShapesAreRefused) {
  ValueIterationShape even;
  even.size = 8;
  EXPECT_THROW(ValueIterationNetwork<float>{even}, std::invalid_argument);
  ValueIterationShape none;
  none.planes = 0;
  EXPECT_THROW(ValueIterationNetwork<float>{none}, std::invalid_argument);
  ValueIterationNetwork<float> net{ValueIterationShape{}};
  std::vector<float> p(static_cast<size_t>(ValueIterationShape{}.parameter_count())), g(p.size()), dz(8);
  EXPECT_THROW(net.backward(p.data(), dz.data(), g.data()), std::logic_error);  // no forward yet
  ValueIterationShape with_extras;
  with_extras.extras = 3;
  ValueIterationNetwork<float> needs(with_extras);
  std::vector<float> q(static_cast<size_t>(with_extras.parameter_count())), m(static_cast<size_t>(4 * 225));
  EXPECT_THROW(needs.forward(q.data(), m.data()), std::invalid_argument);  // extras not given
}

}  // namespace
}  // namespace aos::plan
