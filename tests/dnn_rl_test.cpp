// The DNN-RL baseline (src/plan/dnn_rl_policy.h, train/baselines/dnn_rl_training.h): the
// scorer's gradient against finite differences, the look-ahead equal to really stepping,
// labels deterministic whatever the thread count, a fit that learns a known function, the
// model file's round trip and its errors, and the config's errors.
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
      const auto c = ahead.confidence_after(probe.env(), static_cast<sim::Action>(a), s.target);
      SearchEnvironment env(shipped_detector(), RewardConfig{}, false, 1);
      env.reset(start);
      const SearchStep step = env.step(a);
      ASSERT_EQ(c.has_value(), !step.refused) << s.id << " action " << a;
      refused += step.refused;
      if (c) {
        EXPECT_EQ(*c, env.detection_confidence()) << s.id << " action " << a;
        ++compared;
      }
    }
  }
  EXPECT_GE(compared, 30);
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
  c.hidden = 32, c.epochs = 200, c.batch = 32;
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
