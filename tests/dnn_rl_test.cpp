// The DNN-RL baseline (src/plan/dnn_rl_policy.h, train/baselines/dnn_rl_training.h): the
// scorer's gradient against finite differences, the look-ahead equal to really stepping
// (confidence, refusal and the features there), labels deterministic whatever the thread
// count, a fit that learns a known function, fitted Q iteration's discounted returns on a
// known chain, the label file's round trip and refusals, the loop breaker leaving a
// LookDown/LookUp cycle, the model file's round trip and its errors, and the config's errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/detect/detector_model.h"
#include "tests/shipped_models.h"
#include "src/plan/dnn_rl_policy.h"
#include "src/plan/planner_model.h"
#include "train/baselines/dnn_rl_training.h"
#include "train/search_environment.h"

namespace aos::train {
namespace {

namespace fs = std::filesystem;

using testing_support::shipped_detector;

// n train samples spread over the split (every category among them for n >= 12).
std::vector<benchmark::Sample> train_samples(int n, int stride = 1) {
  const benchmark::BenchmarkConfig config;
  std::vector<benchmark::Sample> out;
  for (int i = 0; i < n; ++i) out.push_back(benchmark::make_sample(config, config.splits[0], i * stride));
  return out;
}

TEST(DnnRlTest, TheScorersGradientMatchesFiniteDifferences) {
  const plan::NbvShape shape{5, 3, 7, 4};
  plan::NbvNetwork<double> net(shape, 6);
  Random rng(3);
  std::vector<double> p(static_cast<size_t>(net.parameter_count()));
  for (double& v : p) v = rng.uniform(-0.8, 0.8);
  Eigen::MatrixXd x(shape.inputs(), 6), target(shape.actions, 6);
  for (int i = 0; i < x.size(); ++i) x.data()[i] = rng.uniform(-1, 1);
  for (int i = 0; i < target.size(); ++i) target.data()[i] = rng.uniform(-1, 1);
  auto loss = [&](const std::vector<double>& params) {
    return 0.5 * (net.forward(params.data(), x).leftCols(6) - target).squaredNorm();
  };
  const Eigen::MatrixXd d = net.forward(p.data(), x).leftCols(6) - target;
  std::vector<double> g(p.size(), 0.0);
  net.backward(p.data(), g.data(), d);
  double worst = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    std::vector<double> plus = p, minus = p;
    plus[i] += 1e-6, minus[i] -= 1e-6;
    const double numeric = (loss(plus) - loss(minus)) / 2e-6;
    worst = std::max(worst, std::abs(numeric - g[i]) / std::max(1.0, std::abs(numeric)));
  }
  EXPECT_LT(worst, 1e-7);
}

// The label of an action is what stepping with it gives: the same frame, the same detector.
TEST(DnnRlTest, TheLookAheadIsWhatSteppingGives) {
  const auto samples = train_samples(6);
  NbvLookAhead ahead(shipped_detector());
  int refused = 0, compared = 0;
  for (const benchmark::Sample& s : samples) {
    const EpisodeStart start{sim::SceneSpec{s.room, s.seed, s.target}, s.start};
    SearchEnvironment probe(shipped_detector(), RewardConfig{}, false, 1);
    probe.reset(start);
    for (int a = 0; a < sim::kActionCount; ++a) {
      const NbvOutcome& o = ahead.look(probe.env(), probe.memory(), static_cast<sim::Action>(a), s.target);
      SearchEnvironment env(shipped_detector(), RewardConfig{}, false, 1);
      env.reset(start);
      const SearchStep step = env.step(a);
      ASSERT_EQ(o.refused, step.refused) << s.id << " action " << a;
      refused += step.refused;
      EXPECT_EQ(o.confidence, env.detection_confidence()) << s.id << " action " << a;
      // The state it leads to is the one the agent would see there, to the bit.
      EXPECT_EQ(o.features.head(72), env.features()) << s.id << " action " << a;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 48);
  EXPECT_GE(refused, 1);  // LookUp or LookDown at a limit, or a move into something
}

TEST(DnnRlTest, LabelsAreTheSameOnAnyNumberOfThreads) {
  DnnRlConfig c;
  c.episodes = 6, c.steps = 4;
  const auto samples = train_samples(18, 97);
  const auto one = label_next_best_views(c, shipped_detector(), samples, 1);
  const auto two = label_next_best_views(c, shipped_detector(), samples, 2);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_GE(one.size(), 12u);
  int refused = 0;
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].input, two[i].input);
    EXPECT_EQ(one[i].gains, two[i].gains);
    EXPECT_EQ(one[i].next, two[i].next);
    EXPECT_EQ(one[i].goes_on, two[i].goes_on);
    for (int a = 0; a < 8; ++a) {
      EXPECT_FLOAT_EQ(one[i].next.col(a).segment(72, 6).sum(), 1.0f);
      EXPECT_EQ(one[i].next(58 + a, a), 1.0f);  // the action is the next state's last
    }
    for (int a = 0; a < 8; ++a) refused += one[i].gains[a] == static_cast<float>(c.refused_gain);
    EXPECT_FLOAT_EQ(one[i].input.segment(72, 6).sum(), 1.0f);  // the target's one-hot
  }
  EXPECT_GE(refused, 1);
}

TEST(DnnRlTest, TheFitLearnsAKnownFunction) {
  // Gains that are a fixed linear function of the input: the fit must get far below the
  // labels' own variance.
  Random rng(9);
  Eigen::MatrixXf A(8, 78);
  for (int i = 0; i < A.size(); ++i) A.data()[i] = static_cast<float>(rng.uniform(-0.1, 0.1));
  std::vector<NbvSample> data(600);
  double variance = 0.0;
  for (NbvSample& s : data) {
    s.input = Eigen::VectorXf::Zero(78);
    for (int i = 0; i < 72; ++i) s.input[i] = static_cast<float>(rng.uniform());
    s.input[72 + rng.index(6)] = 1.0f;
    s.gains = A * s.input;
    variance += s.gains.squaredNorm() / 8.0;
  }
  variance /= data.size();
  DnnRlConfig c;
  c.hidden = 32, c.epochs = 200, c.batch = 32, c.gamma = 0.0, c.iterations = 1;
  c.optimizer.learning_rate = 3e-3;
  std::vector<std::string> lines;
  const plan::NbvModel m = fit_next_best_view(c, data, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_EQ(lines.size(), 200u);
  plan::NbvNetwork<float> net(m.shape, 1);
  double error = 0.0;
  for (const NbvSample& s : data) {
    Eigen::MatrixXf in = s.input;
    error += (net.forward(m.parameters.data(), in).leftCols(1) - s.gains).squaredNorm() / 8.0;
  }
  EXPECT_LT(error / data.size(), 0.1 * variance);  // predicting 0 would give the variance
}

// Fitted Q iteration on a known chain: state i's action 0 leads to state i + 1, the last
// pays 1 and stops; every other action stays and gains nothing. Q(i, 0) = gamma^(N-1-i).
TEST(DnnRlTest, FittedQIterationLearnsDiscountedReturns) {
  constexpr int kStates = 5;
  auto input_of = [](int i, int target) {
    Eigen::VectorXf x = Eigen::VectorXf::Zero(78);
    x[i] = 1.0f;
    x[72 + target] = 1.0f;
    return x;
  };
  std::vector<NbvSample> data;
  for (int target = 0; target < 2; ++target) {
    for (int i = 0; i < kStates; ++i) {
      NbvSample s;
      s.input = input_of(i, target);
      s.gains.setZero();
      s.goes_on.setOnes();
      s.next.resize(78, 8);
      for (int a = 0; a < 8; ++a) s.next.col(a) = s.input;
      if (i + 1 < kStates) {
        s.next.col(0) = input_of(i + 1, target);
      } else {
        s.gains[0] = 1.0f, s.goes_on[0] = 0.0f;
      }
      data.push_back(s);
    }
  }
  DnnRlConfig c;
  c.hidden = 64, c.batch = 10, c.gamma = 0.8, c.iterations = 12, c.epochs = 300;
  c.optimizer.learning_rate = 3e-3;
  const plan::NbvModel m = fit_next_best_view(c, data, nullptr);
  EXPECT_EQ(m.gamma, 0.8);
  plan::NbvNetwork<float> net(m.shape, 1);
  for (const NbvSample& s : data) {
    int i = 0;
    while (s.input[i] == 0.0f) ++i;
    Eigen::MatrixXf in = s.input;
    const auto& q = net.forward(m.parameters.data(), in);
    EXPECT_NEAR(q(0, 0), std::pow(0.8, kStates - 1 - i), 0.03) << "state " << i;
    // Staying: gamma times the state's own best, gamma^(N-i).
    EXPECT_NEAR(q(3, 0), std::pow(0.8, kStates - i), 0.03) << "state " << i;
  }
  // gamma = 0 is the one-step gain: only the last state's action 0 scores.
  c.gamma = 0.0, c.iterations = 1, c.epochs = 600;
  const plan::NbvModel one_step = fit_next_best_view(c, data, nullptr);
  Eigen::MatrixXf first = data[0].input;
  EXPECT_NEAR(net.forward(one_step.parameters.data(), first)(0, 0), 0.0, 0.03);
}

TEST(DnnRlTest, LabelFilesRoundTripAndRefuseOtherLabels) {
  const fs::path dir = fs::temp_directory_path() / "aos_dnn_rl_labels_test";
  fs::create_directories(dir);
  DnnRlConfig c;
  c.episodes = 2, c.steps = 3;
  const auto samples = label_next_best_views(c, shipped_detector(), train_samples(18, 97), 1);
  const std::string labels = benchmark::hash_hex(c.labels_canonical());
  save_nbv_labels(dir / "l.bin", samples, labels, "d0");
  const auto back = load_nbv_labels(dir / "l.bin", labels, "d0");
  ASSERT_EQ(back.size(), samples.size());
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].input, samples[i].input);
    EXPECT_EQ(back[i].gains, samples[i].gains);
    EXPECT_EQ(back[i].next, samples[i].next);
    EXPECT_EQ(back[i].goes_on, samples[i].goes_on);
  }
  auto error_of = [&](const std::string& l, const std::string& d) {
    try {
      load_nbv_labels(dir / "l.bin", l, d);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  DnnRlConfig more = c;
  more.episodes = 3;
  const std::string other = benchmark::hash_hex(more.labels_canonical());
  EXPECT_EQ(error_of(other, "d0"), (dir / "l.bin").string() + ": field 'labels_hash': made with other labels settings (" +
                                       labels + ", this config's " + other +
                                       "): delete the file or name another with --labels");
  EXPECT_NE(error_of(labels, "d1").find("field 'detector_model_hash': made with another detector"), std::string::npos);
  // The fit's settings are not the labels': a gamma does not change their hash.
  DnnRlConfig fit = c;
  fit.gamma = 0.9, fit.iterations = 5, fit.epochs = 2;
  EXPECT_EQ(fit.labels_canonical(), c.labels_canonical());
  EXPECT_NE(fit.canonical(), c.canonical());
  fs::remove_all(dir);
}

// A scorer that always prefers to undo its last look: greedy, it cycles LookDown, LookUp
// for ever; the loop breaker (epsilon) leaves the cycle.
TEST(DnnRlTest, TheLoopBreakerLeavesALookDownLookUpCycle) {
  auto model = std::make_shared<plan::NbvModel>();
  model->shape.hidden = 9;
  plan::NbvNetwork<float> net(model->shape, 1);
  model->parameters.assign(static_cast<size_t>(net.parameter_count()), 0.0f);
  // Hidden unit k copies the last-action one-hot's entry k (k = 0..8, 8 = none).
  const int in = model->shape.inputs(), h = model->shape.hidden;
  auto w1 = [&](int row, int col) -> float& { return model->parameters[static_cast<size_t>(col * h + row)]; };
  for (int k = 0; k < 9; ++k) w1(k, 58 + k) = 1.0f;
  const int w2_at = h * in + h;
  auto w2 = [&](int row, int col) -> float& { return model->parameters[static_cast<size_t>(w2_at + col * 8 + row)]; };
  const int down = static_cast<int>(sim::Action::kLookDown), up = static_cast<int>(sim::Action::kLookUp);
  w2(down, up) = 1.0f;    // after LookUp: LookDown
  w2(up, down) = 1.0f;    // after LookDown: LookUp
  w2(down, 8) = 1.0f;     // first: LookDown
  for (int k = 0; k < 8; ++k) {
    if (k != down && k != up) w2(down, k) = 1.0f;  // after anything else: LookDown
  }
  const benchmark::Sample s = train_samples(4)[3];
  auto run = [&](double epsilon) {
    model->test_epsilon = epsilon;
    plan::DnnRlPolicy policy(model, std::make_shared<detect::ObjectDetector>(shipped_detector()));
    sim::Env env;
    sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    policy.begin_episode(s.id, 7);
    std::vector<int> actions;
    for (int t = 1; t <= 60; ++t) {
      actions.push_back(static_cast<int>(policy.act(o, s.target, t)));
      o = env.step(static_cast<sim::Action>(actions.back())).observation;
    }
    return actions;
  };
  const std::vector<int> greedy = run(0.0);
  for (size_t t = 0; t < greedy.size(); ++t) ASSERT_EQ(greedy[t], t % 2 == 0 ? down : up) << "step " << t;
  const std::vector<int> broken = run(0.05);
  EXPECT_EQ(broken, run(0.05));  // the episode's seed decides
  int others = 0;
  for (const int a : broken) others += a != down && a != up;
  EXPECT_GE(others, 1);
}

TEST(DnnRlTest, ModelFilesRoundTripAndNameTheirKind) {
  const fs::path dir = fs::temp_directory_path() / "aos_dnn_rl_test";
  fs::create_directories(dir);
  plan::NbvModel m;
  m.shape.hidden = 5;
  m.config_hash = "0123456789abcdef", m.detector_model_hash = "fedcba9876543210", m.states = 42;
  m.parameters.resize(static_cast<size_t>(plan::NbvNetwork<float>(m.shape, 1).parameter_count()));
  for (size_t i = 0; i < m.parameters.size(); ++i) m.parameters[i] = 0.25f * static_cast<float>(i);
  plan::save_nbv_model(dir / "m.bin", m);
  const plan::NbvModel back = plan::load_nbv_model(dir / "m.bin");
  EXPECT_EQ(back.parameters, m.parameters);
  EXPECT_EQ(back.shape.hidden, 5);
  EXPECT_EQ(back.states, 42);
  EXPECT_EQ(back.config_hash, m.config_hash);
  EXPECT_EQ(back.test_epsilon, m.test_epsilon);
  EXPECT_EQ(back.gamma, m.gamma);
  auto error_of = [](const fs::path& p) {
    try {
      plan::load_nbv_model(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const fs::path planner = fs::path(AOS_SOURCE_DIR) / "models" / "planner.bin";
  EXPECT_EQ(error_of(planner), planner.string() +
                                   ": not a DNN-RL next-best-view model: it is a planner model ('AOSPLNR1', not "
                                   "'AOSNBV01')");
  std::string bytes;
  {
    std::ifstream in(dir / "m.bin", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes[bytes.size() / 2] ^= 1;
  std::ofstream(dir / "bad.bin", std::ios::binary) << bytes;
  EXPECT_EQ(error_of(dir / "bad.bin"), (dir / "bad.bin").string() + ": checksum mismatch: the file is truncated or corrupted");
  fs::remove_all(dir);
}

TEST(DnnRlTest, BadConfigKeysAndValuesNameTheKey) {
  auto error_of = [](const std::string& text) {
    try {
      parse_dnn_rl_config(text, "d.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("labels: {episodez: 3}\n"), "d.yaml: key 'labels.episodez': unknown key");
  EXPECT_EQ(error_of("labels: {greedy_fraction: 2}\n"), "d.yaml: key 'labels.greedy_fraction': must be in [0, 1], got 2");
  EXPECT_EQ(error_of("method: dqn\n"), "d.yaml: key 'method': expected dnn-rl, got 'dqn'");
  const DnnRlConfig shipped = load_dnn_rl_config(fs::path(AOS_SOURCE_DIR) / "configs" / "baselines" / "dnn_rl.yaml");
  EXPECT_EQ(shipped.canonical(), DnnRlConfig{}.canonical());  // the file states the defaults
}

// The shipped model (when present) carries its config's hash and the shipped detector's.
TEST(DnnRlTest, TheShippedModelCarriesItsConfigsAndDetectorsHashes) {
  const fs::path root(AOS_SOURCE_DIR);
  const fs::path path = root / "models" / "baselines" / "dnn_rl.bin";
  if (!fs::exists(path)) GTEST_SKIP() << path << " is not shipped";
  const plan::NbvModel m = plan::load_nbv_model(path);
  EXPECT_EQ(m.config_hash,
            benchmark::hash_hex(load_dnn_rl_config(root / "configs" / "baselines" / "dnn_rl.yaml").canonical()));
  EXPECT_EQ(m.detector_model_hash, plan::file_hash(root / "models" / "detector.json"));
  EXPECT_GT(m.states, 10000);
}

}  // namespace
}  // namespace aos::train
