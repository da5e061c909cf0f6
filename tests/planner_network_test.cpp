// The planner's layers and whole network against central finite differences (in double),
// the A2C loss gradient, the optimiser, and a deliberately wrong backward pass that the
// same check must reject.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "src/common/random.h"
#include "train/a2c_loss.h"
#include "src/plan/nn_layers.h"
#include "train/optimizer.h"
#include "src/plan/planner_network.h"

namespace aos::train {
namespace {

using Md = Eigen::MatrixXd;

Md random_matrix(int r, int c, Random& rng, double scale = 1.0) {
  Md m(r, c);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(-scale, scale);
  return m;
}

std::vector<double> random_vector(int n, Random& rng, double scale = 1.0) {
  std::vector<double> v(static_cast<size_t>(n));
  for (double& x : v) x = rng.uniform(-scale, scale);
  return v;
}

/// Largest |analytic - numeric| / max(1, |numeric|) over the entries of `x`, with central
/// differences of `loss` (step 1e-6).
double gradient_error(std::vector<double>& x, const std::vector<double>& analytic, const std::function<double()>& loss) {
  double worst = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double keep = x[i];
    x[i] = keep + 1e-6;
    const double up = loss();
    x[i] = keep - 1e-6;
    const double down = loss();
    x[i] = keep;
    const double numeric = (up - down) / 2e-6;
    worst = std::max(worst, std::abs(analytic[i] - numeric) / std::max(1.0, std::abs(numeric)));
  }
  return worst;
}

TEST(PlannerLayers, LinearGradientsMatchFiniteDifferences) {
  Random rng(1);
  plan::nn::Linear<double> layer{5, 4, 3};  // offset 3: the layout is respected
  std::vector<double> p = random_vector(3 + layer.parameter_count(), rng);
  Md x = random_matrix(5, 3, rng), weights = random_matrix(4, 3, rng), y(4, 3);
  auto loss = [&] {
    layer.forward(p.data(), x, y);
    return (weights.array() * y.array()).sum();
  };
  std::vector<double> g(p.size(), 0.0);
  loss();
  Md dx(5, 3);
  plan::nn::Out<double> dx_ref(dx);
  layer.backward(p.data(), g.data(), x, weights, &dx_ref);
  EXPECT_LT(gradient_error(p, g, loss), 1e-7);
  EXPECT_EQ(g[0], 0.0);  // before the offset: untouched
  std::vector<double> xv(x.data(), x.data() + x.size()), dxv(dx.data(), dx.data() + dx.size());
  auto loss_x = [&] {
    x = Eigen::Map<Md>(xv.data(), 5, 3);
    return loss();
  };
  EXPECT_LT(gradient_error(xv, dxv, loss_x), 1e-7);
}

TEST(PlannerLayers, EmbeddingGradientsAccumulateRepeatedIndices) {
  Random rng(2);
  plan::nn::Embedding<double> e{4, 3, 0};
  std::vector<double> p = random_vector(e.parameter_count(), rng);
  const int index[5] = {2, 0, 2, 3, 2};
  Md weights = random_matrix(3, 5, rng), y(3, 5);
  auto loss = [&] {
    e.forward(p.data(), index, y);
    return (weights.array() * y.array()).sum();
  };
  std::vector<double> g(p.size(), 0.0);
  loss();
  e.backward(g.data(), index, weights);
  EXPECT_LT(gradient_error(p, g, loss), 1e-7);
  // Row 1 of the table (index 1) is never used: zero gradient.
  for (int r = 0; r < 3; ++r) EXPECT_EQ(g[static_cast<size_t>(1 * 3 + r)], 0.0);
}

TEST(PlannerLayers, LstmGradientsMatchFiniteDifferences) {
  Random rng(3);
  plan::nn::Lstm<double> lstm{4, 3, 0};
  std::vector<double> p = random_vector(lstm.parameter_count(), rng, 0.7);
  plan::nn::LstmCache<double> cache;
  cache.resize(4, 3, 2);
  const Md x = random_matrix(4, 2, rng), h0 = random_matrix(3, 2, rng), c0 = random_matrix(3, 2, rng);
  const Md wh = random_matrix(3, 2, rng), wc = random_matrix(3, 2, rng);
  std::vector<double> inputs(x.data(), x.data() + x.size());
  inputs.insert(inputs.end(), h0.data(), h0.data() + h0.size());
  inputs.insert(inputs.end(), c0.data(), c0.data() + c0.size());
  auto loss = [&] {
    cache.x = Eigen::Map<const Md>(inputs.data(), 4, 2);
    cache.h_prev = Eigen::Map<const Md>(inputs.data() + 8, 3, 2);
    cache.c_prev = Eigen::Map<const Md>(inputs.data() + 14, 3, 2);
    lstm.forward(p.data(), cache);
    return (wh.array() * cache.h.array()).sum() + (wc.array() * cache.c.array()).sum();
  };
  loss();
  std::vector<double> g(p.size(), 0.0);
  plan::nn::LstmScratch<double> scratch;
  scratch.resize(3, 2);
  Md dx(4, 2), dh(3, 2), dc(3, 2);
  lstm.backward(p.data(), g.data(), cache, wh, wc, scratch, dx, dh, dc);
  EXPECT_LT(gradient_error(p, g, loss), 1e-7);
  std::vector<double> dinputs(dx.data(), dx.data() + dx.size());
  dinputs.insert(dinputs.end(), dh.data(), dh.data() + dh.size());
  dinputs.insert(dinputs.end(), dc.data(), dc.data() + dc.size());
  EXPECT_LT(gradient_error(inputs, dinputs, loss), 1e-7);
}

TEST(PlannerLayers, CheckRejectsABackwardPassWithoutTheReluMask) {
  // Linear -> ReLU with the mask forgotten in the backward pass: the check must fail.
  Random rng(4);
  plan::nn::Linear<double> layer{3, 6, 0};
  std::vector<double> p = random_vector(layer.parameter_count(), rng);
  const Md x = random_matrix(3, 4, rng), weights = random_matrix(6, 4, rng);
  Md y(6, 4);
  auto loss = [&] {
    layer.forward(p.data(), x, y);
    plan::nn::relu_in_place<double>(y);
    return (weights.array() * y.array()).sum();
  };
  loss();
  ASSERT_GT((y.array() == 0.0).count(), 0) << "the test needs some units below zero";
  std::vector<double> right(p.size(), 0.0), wrong(p.size(), 0.0);
  Md dy = weights;
  layer.backward(p.data(), wrong.data(), x, dy, nullptr);  // no mask
  plan::nn::relu_backward_in_place<double>(y, dy);
  layer.backward(p.data(), right.data(), x, dy, nullptr);
  EXPECT_LT(gradient_error(p, right, loss), 1e-7);
  EXPECT_GT(gradient_error(p, wrong, loss), 1e-2);
}

plan::NetworkShape small_shape(int actions = 5) {
  plan::NetworkShape s;
  s.features = 6, s.visual = 5, s.word = 4, s.targets = 3, s.hidden = 4, s.time = 3, s.max_steps = 8;
  s.actions = actions;
  return s;
}

// The loss of a whole segment: fixed random weights on every step's logits and values.
struct SegmentProblem {
  plan::NetworkShape shape = small_shape();
  static constexpr int kBatch = 3, kSteps = 4;
  plan::PlannerNetwork<double> net{shape, kBatch, kSteps};

  SegmentProblem(Random& rng, const plan::NetworkShape& s) : shape(s), net(s, kBatch, kSteps) { fill(rng); }
  std::vector<Md> features, dlogits, dvalues;
  std::vector<std::vector<int>> target, time;
  std::vector<std::vector<std::uint8_t>> reset;
  Md h0, c0;

  explicit SegmentProblem(Random& rng) { fill(rng); }
  void fill(Random& rng) {
    for (int s = 0; s < kSteps; ++s) {
      features.push_back(random_matrix(shape.features, kBatch, rng));
      dlogits.push_back(random_matrix(shape.actions, kBatch, rng));
      dvalues.push_back(random_matrix(1, kBatch, rng));
      target.push_back({0, 2, 1});
      time.push_back({s, s + 2, 7 - s});
      // Column 1 starts a new episode at step 2: no gradient may cross it.
      reset.push_back({static_cast<std::uint8_t>(s == 0), static_cast<std::uint8_t>(s == 2), 0});
    }
    h0 = random_matrix(shape.hidden, kBatch, rng);
    c0 = random_matrix(shape.hidden, kBatch, rng);
  }
  double loss(const std::vector<double>& p) {
    net.begin_segment(h0, c0);
    double l = 0.0;
    for (int s = 0; s < kSteps; ++s) {
      net.forward_step(p.data(), s, features[s], target[s].data(), time[s].data(), reset[s].data());
      l += (dlogits[s].array() * net.logits(s).array()).sum() + (dvalues[s].array() * net.values(s).array()).sum();
    }
    return l;
  }
  std::vector<double> gradient(const std::vector<double>& p) {
    loss(p);
    std::vector<double> g(p.size(), 0.0);
    net.backward(p.data(), g.data(), kSteps, dlogits, dvalues);
    return g;
  }
};

TEST(PlannerNetworkTest, WholeNetworkGradientMatchesFiniteDifferences) {
  Random rng(5);
  SegmentProblem problem(rng);
  std::vector<double> p(static_cast<size_t>(problem.net.parameter_count()));
  problem.net.initialise(p.data(), 7);
  for (double& v : p) v += rng.uniform(-0.3, 0.3);  // away from the initial symmetries
  const std::vector<double> g = problem.gradient(p);
  EXPECT_LT(gradient_error(p, g, [&] { return problem.loss(p); }), 1e-6);
}

// TD-RL's siamese target branch: the target image's features go through the observation's
// own FC, so visual_fc's gradient sums both branches; the image table gets none.
TEST(PlannerNetworkTest, SiameseTargetImageGradientMatchesFiniteDifferences) {
  Random rng(15);
  plan::NetworkShape shape = small_shape();
  shape.target_images = true, shape.word = shape.visual;
  SegmentProblem problem(rng, shape);
  std::vector<double> p(static_cast<size_t>(problem.net.parameter_count()));
  EXPECT_EQ(static_cast<int>(p.size()), plan::planner_parameter_count(shape));
  problem.net.initialise(p.data(), 7);
  const plan::nn::Embedding<double>& table = problem.net.word_embedding;
  ASSERT_EQ(table.dim, shape.features);
  ASSERT_EQ(table.vocabulary, shape.targets);
  for (int i = 0; i < table.parameter_count(); ++i) EXPECT_EQ(p[static_cast<size_t>(table.offset + i)], 0.0);
  for (double& v : p) v += rng.uniform(-0.3, 0.3);  // the table now holds "image features" too
  const std::vector<double> g = problem.gradient(p);
  double worst = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    const bool in_table = static_cast<int>(i) >= table.offset && static_cast<int>(i) < table.offset + table.parameter_count();
    if (in_table) {
      EXPECT_EQ(g[i], 0.0) << "the image table is an input, not trained";
      continue;
    }
    const double keep = p[i];
    p[i] = keep + 1e-6;
    const double up = problem.loss(p);
    p[i] = keep - 1e-6;
    const double down = problem.loss(p);
    p[i] = keep;
    const double numeric = (up - down) / 2e-6;
    worst = std::max(worst, std::abs(g[i] - numeric) / std::max(1.0, std::abs(numeric)));
  }
  EXPECT_LT(worst, 1e-6);
  // Different images give different outputs (the branch is live).
  problem.loss(p);
  const Md first = problem.net.logits(0);
  for (auto& t : problem.target) t = {1, 0, 2};
  problem.loss(p);
  EXPECT_GT((problem.net.logits(0) - first).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(PlannerNetworkTest, CorruptedNetworkGradientIsRejected) {
  Random rng(6);
  SegmentProblem problem(rng);
  std::vector<double> p(static_cast<size_t>(problem.net.parameter_count()));
  problem.net.initialise(p.data(), 7);
  for (double& v : p) v += rng.uniform(-0.3, 0.3);
  std::vector<double> g = problem.gradient(p);
  // The LSTM's recurrent weights: a wrong entry there (as a BPTT bug would leave) fails.
  g[static_cast<size_t>(problem.net.lstm.offset + 4 * problem.shape.hidden * problem.net.lstm.in + 3)] += 0.05;
  EXPECT_GT(gradient_error(p, g, [&] { return problem.loss(p); }), 1e-2);
}

TEST(PlannerNetworkTest, InitialisationIsDeterministicAndNearUniform) {
  const plan::NetworkShape shape = small_shape();
  plan::PlannerNetwork<float> net(shape, 2, 1);
  std::vector<float> a(static_cast<size_t>(net.parameter_count())), b(a.size()), c(a.size());
  net.initialise(a.data(), 11);
  net.initialise(b.data(), 11);
  net.initialise(c.data(), 12);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  Eigen::MatrixXf x = Eigen::MatrixXf::Ones(shape.features, 2);
  const int target[2] = {0, 1}, time[2] = {0, 1};
  const std::uint8_t reset[2] = {1, 1};
  net.begin_segment_zero();
  net.forward_step(a.data(), 0, x, target, time, reset);
  EXPECT_LT(net.logits(0).cwiseAbs().maxCoeff(), 0.2f);  // small policy head: near-uniform
}

TEST(PlannerNetworkTest, ParameterCountIsTheSumOfTheLayers) {
  const plan::NetworkShape s = small_shape();
  const plan::PlannerNetwork<float> net(s, 1, 1);
  const int expected = (s.features * s.visual + s.visual) + s.targets * s.word +
                       4 * s.hidden * (s.visual + s.word + s.hidden + 1) + s.max_steps * s.time +
                       (s.hidden + s.time + 1) * s.actions + (s.hidden + s.time + 1);
  EXPECT_EQ(net.parameter_count(), expected);
}

TEST(A2cLossTest, GradientMatchesFiniteDifferences) {
  Random rng(8);
  const int n = 9;
  std::vector<double> logits = random_vector(n, rng, 2.0);
  const int taken = 4;
  const double advantage = 0.7, ret = 1.3, alpha = 0.01, beta = 0.5, scale = 0.25;
  std::vector<double> p(n), d(n);
  double dv = 0.0;
  double value = 0.4;
  auto total = [&](const std::vector<double>& z, double v) {
    std::vector<double> pp(n), dd(n);
    double dvv;
    const auto l = a2c_step_loss<double>(z.data(), n, taken, advantage, ret, v, alpha, beta, 1.0, pp.data(), dd.data(), &dvv);
    return scale * (l.policy - alpha * l.entropy + beta * l.value);
  };
  a2c_step_loss<double>(logits.data(), n, taken, advantage, ret, value, alpha, beta, scale, p.data(), d.data(), &dv);
  EXPECT_LT(gradient_error(logits, d, [&] { return total(logits, value); }), 1e-8);
  std::vector<double> v{value}, dvs{dv};
  EXPECT_LT(gradient_error(v, dvs, [&] { return total(logits, v[0]); }), 1e-8);
  double sum = 0.0;
  for (const double q : p) sum += q;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

TEST(OptimizerTest, AdamAndRmspropMinimiseAQuadraticAndClip) {
  for (const char* method : {"adam", "rmsprop"}) {
    OptimizerOptions o;
    o.method = method;
    o.learning_rate = 0.05;
    o.max_gradient_norm = 1.0;
    Optimizer opt(o, 2);
    std::vector<float> x = {3.0f, -2.0f}, g(2);
    double first_norm = 0.0;
    for (int i = 0; i < 2000; ++i) {
      g[0] = 2.0f * (x[0] - 1.0f) * 10.0f, g[1] = 2.0f * (x[1] + 0.5f) * 10.0f;
      const double norm = opt.step(x.data(), g.data());
      if (i == 0) first_norm = norm;
    }
    EXPECT_NEAR(x[0], 1.0f, 0.05f) << method;
    EXPECT_NEAR(x[1], -0.5f, 0.05f) << method;
    EXPECT_NEAR(first_norm, std::sqrt(40.0 * 40.0 + 30.0 * 30.0), 1e-3);  // reported before clipping
  }
}

}  // namespace
}  // namespace aos::train
