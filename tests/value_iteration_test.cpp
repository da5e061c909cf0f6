// CMP's value iteration network (src/plan/value_iteration.h): an analytic value map, the
// gradient against central finite differences for every parameter and map cell, and bad
// shapes; and CMP's two-scale, goal-conditioned planner (src/plan/cmp_network.h): its
// gradient through both scales and the upsampling, and the goal's reward weights.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "src/plan/cmp_network.h"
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

// The two scales: the coarse network's values reach the fine one's map through the
// bilinear upsampling; every parameter of both, for two goals, against central differences.
TEST(CmpNetwork, GradientThroughBothScalesMatchesFiniteDifferences) {
  CmpNetworkShape shape;
  shape.channels = 2, shape.fine_size = 7, shape.coarse_size = 5, shape.scale = 3, shape.planes = 3;
  shape.iterations = 3, shape.actions = 4, shape.extras = 2, shape.goals = 3;
  CmpNetwork<double> net(shape);
  std::mt19937 rng(17);
  std::normal_distribution<double> normal(0.0, 0.5);
  // The head's outputs: 4 logits, then the value.
  std::vector<double> p(static_cast<size_t>(shape.parameter_count())), fine(2 * 49), coarse(2 * 25), dlogits(5),
      extra{0.7, -0.4};
  for (double& x : p) x = normal(rng);
  for (double& x : fine) x = normal(rng);
  for (double& x : coarse) x = normal(rng);
  for (double& x : dlogits) x = normal(rng);
  for (const int goal : {0, 2}) {
    auto loss = [&](const std::vector<double>& params) {
      const auto& z = net.forward(params.data(), fine.data(), coarse.data(), extra.data(), goal);
      double l = 0.0;
      for (int o = 0; o < 5; ++o) l += dlogits[static_cast<size_t>(o)] * z[o];
      return l;
    };
    loss(p);
    std::vector<double> grad(p.size(), 0.0);
    net.backward(p.data(), dlogits.data(), grad.data());
    const double h = 1e-6;
    int coarse_nonzero = 0, other_goal_nonzero = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      std::vector<double> plus = p, minus = p;
      plus[i] += h, minus[i] -= h;
      const double numeric = (loss(plus) - loss(minus)) / (2 * h);
      EXPECT_NEAR(grad[i], numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << "goal " << goal << " parameter " << i;
      if (i < static_cast<size_t>(shape.coarse().parameter_count()) && grad[i] != 0.0) ++coarse_nonzero;
      // The other goals' reward weights (coarse: the first goals * (channels + 1)) get nothing.
      if (i < static_cast<size_t>(shape.goals * (shape.channels + 1)) && static_cast<int>(i) / (shape.channels + 1) != goal &&
          grad[i] != 0.0) {
        ++other_goal_nonzero;
      }
    }
    EXPECT_GT(coarse_nonzero, 10) << "the coarse scale must be reached";
    EXPECT_EQ(other_goal_nonzero, 0);
  }
  // The goal changes the plan: the same maps give other logits for another goal.
  const auto z0 = net.forward(p.data(), fine.data(), coarse.data(), extra.data(), 0);
  const std::vector<double> first(z0.data(), z0.data() + 4);
  const auto& z1 = net.forward(p.data(), fine.data(), coarse.data(), extra.data(), 1);
  EXPECT_GT(std::abs(z1[0] - first[0]) + std::abs(z1[1] - first[1]), 1e-6);
}

// The upsampling: the centre fine cell reads the centre coarse cell, and a fine cell
// `scale` cells off reads the next coarse cell exactly.
TEST(CmpNetwork, TheUpsamplingLinesTheScalesUpAroundTheAgent) {
  CmpNetworkShape shape;
  shape.channels = 1, shape.fine_size = 7, shape.coarse_size = 5, shape.scale = 3, shape.planes = 1;
  shape.iterations = 0, shape.actions = 1, shape.extras = 0, shape.goals = 1;
  CmpNetwork<double> net(shape);
  // Coarse: R = M (w = 1, b = 0), one plane whose K_R is the identity: V = M.
  std::vector<double> p(static_cast<size_t>(shape.parameter_count()), 0.0);
  p[0] = 1.0;
  p[static_cast<size_t>(net.coarse().kernel_r_offset() + 4)] = 1.0;
  std::vector<double> coarse(25), fine(49, 0.0), extra;
  for (int i = 0; i < 25; ++i) coarse[static_cast<size_t>(i)] = i;
  net.forward(p.data(), fine.data(), coarse.data(), nullptr, 0);
  const double* up = net.coarse_values_at_fine();
  EXPECT_DOUBLE_EQ(up[3 * 7 + 3], 12.0);      // the agent's cell: coarse (2, 2)
  EXPECT_DOUBLE_EQ(up[0 * 7 + 3], 7.0);       // 3 fine rows ahead: coarse (1, 2)
  EXPECT_DOUBLE_EQ(up[3 * 7 + 6], 13.0);      // 3 fine columns right: coarse (2, 3)
  EXPECT_NEAR(up[3 * 7 + 4], 12.0 + 1.0 / 3.0, 1e-12);  // a third of the way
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
