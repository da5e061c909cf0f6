// The DQN baseline (src/plan/dqn_policy.h, train/baselines/dqn_training.h): the reward, the
// frame stack, training that does not depend on the thread count, checkpoints that resume
// and refuse another config, the model file and the config's errors. (The Q-network is
// NbvNetwork, gradient-checked in dnn_rl_test.cpp.)
#include <gtest/gtest.h>

#include <filesystem>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/common/stop_signal.h"
#include "src/detect/detector_model.h"
#include "tests/shipped_models.h"
#include "src/plan/dqn_policy.h"
#include "src/plan/planner_model.h"
#include "train/baselines/dqn_training.h"

namespace aos::train {
namespace {

namespace fs = std::filesystem;

using testing_support::shipped_detector;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(DqnTest, TheRewardIsTheSignOfTheIousChangeAndTheTerminalOnes) {
  const DqnConfig c;
  EXPECT_EQ(dqn_reward(c, 0.1, 0.2, false, false), 1.0f);
  EXPECT_EQ(dqn_reward(c, 0.2, 0.1, false, false), -1.0f);
  EXPECT_EQ(dqn_reward(c, 0.0, 0.0, false, false), 0.0f);
  EXPECT_EQ(dqn_reward(c, 0.2, 0.3, true, false), 4.0f);
  EXPECT_EQ(dqn_reward(c, 0.1, 0.1, false, true), -3.0f);
}

TEST(DqnTest, TheFrameStackHoldsTheNewestFirstThenTheTarget) {
  plan::FrameStack stack(3);
  Eigen::MatrixXf in(3 * 72 + 6, 2);
  in.setConstant(7.0f);
  stack.input(2, in, 1);
  EXPECT_EQ(in.col(1).head(216).squaredNorm(), 0.0f);  // zeros before the first frame
  EXPECT_EQ(in(216 + 2, 1), 1.0f);
  EXPECT_EQ(in.col(1).tail(6).sum(), 1.0f);
  EXPECT_EQ(in(0, 0), 7.0f);  // other columns untouched
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f}) {
    plan::EncodedObservation f = plan::EncodedObservation::Constant(v);
    stack.push(f);
  }
  stack.input(0, in, 0);
  EXPECT_EQ(in(0, 0), 4.0f);
  EXPECT_EQ(in(72, 0), 3.0f);
  EXPECT_EQ(in(215, 0), 2.0f);
  stack.clear();
  stack.input(0, in, 0);
  EXPECT_EQ(in.col(0).head(216).squaredNorm(), 0.0f);
}

DqnConfig tiny() {
  DqnConfig c;
  c.envs = 4, c.steps_per_iteration = 4, c.env_steps = 96, c.replay = 64, c.warmup = 32, c.batch = 16;
  c.updates_per_iteration = 2, c.target_every = 3, c.checkpoint_every = 32, c.hidden = 16;
  return c;
}

std::vector<benchmark::Sample> train_samples() {
  const benchmark::BenchmarkConfig config;
  std::vector<benchmark::Sample> out;
  for (int i = 0; i < 18; ++i) out.push_back(benchmark::make_sample(config, config.splits[0], i * 97));
  return out;
}

TEST(DqnTest, TrainingIsTheSameOnAnyNumberOfThreadsAndResumes) {
  const auto samples = train_samples();
  const fs::path dir = fs::temp_directory_path() / "aos_dqn_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  DqnTrainingOptions options;
  options.config_hash = "c0ffee", options.detector_model_hash = "d0d0";
  options.threads = 1;
  const plan::DqnModel one = train_dqn(tiny(), shipped_detector(), samples, options);
  options.threads = 2;
  options.checkpoint = dir / "m.ckpt";
  const plan::DqnModel two = train_dqn(tiny(), shipped_detector(), samples, options);
  EXPECT_EQ(one.parameters, two.parameters);
  EXPECT_EQ(one.env_steps, 96);
  ASSERT_TRUE(fs::exists(dir / "m.ckpt"));
  // A stop asked for at the first progress point (32 env steps; a SIGTERM would set the same
  // flag) writes a checkpoint at the next iteration and ends the run; resumed, on 1 thread,
  // it gives the uninterrupted run's bytes: the replay buffer, the environments' episodes
  // and streams and the sampler's state are all in the checkpoint.
  {
    DqnTrainingOptions stopping = options;
    stopping.checkpoint = dir / "s.ckpt";
    stopping.log = [](const std::string&) { set_stop_requested(true); };
    EXPECT_THROW(train_dqn(tiny(), shipped_detector(), samples, stopping), StopRequested);
    set_stop_requested(false);
    ASSERT_TRUE(fs::exists(dir / "s.ckpt"));
    stopping.log = nullptr;
    stopping.resume = true;
    stopping.threads = 1;
    EXPECT_EQ(train_dqn(tiny(), shipped_detector(), samples, stopping).parameters, one.parameters);
  }
  // Resuming the finished run with a larger budget continues from its step count.
  DqnConfig longer = tiny();
  longer.env_steps = 160;
  options.resume = true;
  const plan::DqnModel resumed = train_dqn(longer, shipped_detector(), samples, options);
  EXPECT_EQ(resumed.env_steps, 160);
  EXPECT_NE(resumed.parameters, two.parameters);
  options.config_hash = "other";
  EXPECT_EQ(error_of([&] { train_dqn(longer, shipped_detector(), samples, options); }),
            (dir / "m.ckpt").string() + ": field 'config_hash': c0ffee, but the config hashes to other");
  fs::remove_all(dir);
}

TEST(DqnTest, ModelFilesRoundTripAndNameTheirKind) {
  const fs::path dir = fs::temp_directory_path() / "aos_dqn_model_test";
  fs::create_directories(dir);
  plan::DqnModel m;
  m.stack = 2;
  m.shape = plan::dqn_shape(2, 5);
  m.config_hash = "a", m.detector_model_hash = "b", m.env_steps = 7;
  m.parameters.resize(static_cast<size_t>(plan::NbvNetwork<float>(m.shape, 1).parameter_count()), 0.5f);
  plan::save_dqn_model(dir / "q.bin", m);
  const plan::DqnModel back = plan::load_dqn_model(dir / "q.bin");
  EXPECT_EQ(back.parameters, m.parameters);
  EXPECT_EQ(back.stack, 2);
  EXPECT_EQ(back.shape.inputs(), 2 * 72 + 6);
  EXPECT_EQ(back.test_epsilon, 0.05);
  const fs::path planner = fs::path(AOS_SOURCE_DIR) / "models" / "planner.bin";
  EXPECT_EQ(error_of([&] { plan::load_dqn_model(planner); }),
            planner.string() + ": not a DQN model: it is a planner model ('AOSPLNR1', not 'AOSDQN01')");
  fs::remove_all(dir);
}

TEST(DqnTest, BadConfigKeysAndValuesNameTheKey) {
  EXPECT_EQ(error_of([] { parse_dqn_config("dqn: {gama: 0.9}\n", "q.yaml"); }), "q.yaml: key 'dqn.gama': unknown key");
  EXPECT_EQ(error_of([] { parse_dqn_config("dqn: {replay: 10, warmup: 20}\n", "q.yaml"); }),
            "q.yaml: key 'dqn.warmup': must be at most dqn.replay (10)");
  EXPECT_EQ(error_of([] { parse_dqn_config("method: dnn-rl\n", "q.yaml"); }),
            "q.yaml: key 'method': expected dqn, got 'dnn-rl'");
  const fs::path root(AOS_SOURCE_DIR);
  EXPECT_EQ(load_dqn_config(root / "configs" / "baselines" / "dqn.yaml").canonical(), DqnConfig{}.canonical());
}

TEST(DqnTest, TheShippedModelCarriesItsConfigsAndDetectorsHashes) {
  const fs::path root(AOS_SOURCE_DIR);
  const fs::path path = root / "models" / "baselines" / "dqn.bin";
  if (!fs::exists(path)) GTEST_SKIP() << path << " is not shipped";
  const plan::DqnModel m = plan::load_dqn_model(path);
  EXPECT_EQ(m.config_hash, benchmark::hash_hex(load_dqn_config(root / "configs" / "baselines" / "dqn.yaml").canonical()));
  EXPECT_EQ(m.detector_model_hash, plan::file_hash(root / "models" / "detector.json"));
  EXPECT_EQ(m.env_steps, DqnConfig{}.env_steps);
}

}  // namespace
}  // namespace aos::train
