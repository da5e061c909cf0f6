// The CMP baseline (src/plan/cmp_policy.h, train/baselines/cmp_training.h): its inputs
// (the refused-move flag, the horizon, the goal and the detector's evidence), the model
// file's round trip and bad files (the first, single-scale format refused), the
// policy's determinism, and a tiny DAgger run that learns the expert's actions and gives
// the same bytes on 1 and 2 threads. The map and the value iteration network have their
// own tests (egocentric_map_test.cpp, value_iteration_test.cpp).
#include <algorithm>
#include <fstream>

#include <gtest/gtest.h>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/detect/detector.h"
#include "src/plan/cmp_policy.h"
#include "src/plan/methods.h"
#include "src/plan/planner_model.h"
#include "tests/planner_test_support.h"
#include "tests/shipped_models.h"
#include "train/baselines/cmp_a2c.h"
#include "train/baselines/cmp_training.h"
#include "train/planner_config.h"

namespace aos::train {
namespace {

using testing_support::expect_input_error;
using testing_support::scratch;
using testing_support::shipped_detector;

const std::vector<benchmark::Sample>& train_samples() { return testing_support::every_category_train_samples(); }

CmpConfig tiny_config() {
  CmpConfig c;
  c.rounds = 1, c.episodes = 12, c.max_steps = 12, c.epochs = 6, c.batch = 16, c.iterations = 4;
  return c;
}

TEST(CmpInputs, ARefusedMoveAndTheHorizonReachTheHead) {
  const benchmark::Sample& s = train_samples()[0];
  sim::Env env;
  sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  plan::CmpInputs inputs(plan::EgocentricMapOptions{}, plan::cmp_shape(15, 3, 8, 10));
  detect::ObjectDetector detector(shipped_detector());
  inputs.begin();
  detector.analyse(o);
  inputs.observe(o, detector, std::nullopt, s.target, std::nullopt);
  EXPECT_EQ(inputs.extra()[6], 0.0f);
  // The goal: the target's one-hot, and the goal index the planner's reward maps use.
  for (int k = 0; k < 6; ++k) EXPECT_EQ(inputs.extra()[7 + static_cast<size_t>(k)], k == detect::class_index(s.target) ? 1.0f : 0.0f);
  EXPECT_EQ(inputs.goal(), detect::class_index(s.target));
  // Walk ahead until the room refuses: the pose stays, and the flag says so.
  bool refused = false;
  for (int k = 0; k < 60 && !refused; ++k) {
    const sim::StepResult r = env.step(sim::Action::kMoveAhead);
    detector.analyse(r.observation);
    inputs.observe(r.observation, detector, std::nullopt, s.target, sim::Action::kMoveAhead);
    refused = !r.success;
    EXPECT_EQ(inputs.extra()[6], refused ? 1.0f : 0.0f) << k;
    o = r.observation;
  }
  ASSERT_TRUE(refused);
  // A look is not a move: no flag; the horizon's one-hot follows the camera.
  const sim::StepResult r = env.step(sim::Action::kLookDown);
  detector.analyse(r.observation);
  inputs.observe(r.observation, detector, std::nullopt, s.target, sim::Action::kLookDown);
  EXPECT_EQ(inputs.extra()[6], 0.0f);
  const int h = (r.observation.pose.horizon_deg + 30) / 30;
  for (int k = 0; k < 4; ++k) EXPECT_EQ(inputs.extra()[static_cast<size_t>(k)], k == h ? 1.0f : 0.0f);
  EXPECT_EQ(inputs.extra()[4], 0.0f);  // no detection given
  // The detector's evidence for the target reached the belief channel of some cell.
  const auto& m = inputs.coarse_map();
  const int n = 15 * 15;
  float belief = 0.0f;
  for (int i = 0; i < n; ++i) belief = std::max(belief, m[static_cast<size_t>(plan::EgocentricMap::kBelief * n + i)]);
  EXPECT_GT(belief, 0.0f);
}

TEST(CmpModelFile, RoundTripsAndBadFilesNameTheProblem) {
  plan::CmpModel m;
  m.shape = plan::cmp_shape(15, 3, 8, 10);
  m.config_hash = "c", m.detector_model_hash = "d", m.states = 42;
  m.parameters.assign(static_cast<size_t>(m.shape.parameter_count()), 0.25f);
  m.parameters[3] = -1.5f;
  const auto path = scratch("cmp.bin");
  plan::save_cmp_model(path, m);
  const plan::CmpModel back = plan::load_cmp_model(path);
  EXPECT_EQ(back.parameters, m.parameters);
  EXPECT_EQ(back.shape, m.shape);
  EXPECT_EQ(back.map.size, 15);
  EXPECT_EQ(back.map.cell_m, 0.25);
  EXPECT_EQ(back.config_hash, "c");
  EXPECT_EQ(back.states, 42);
  // Too few parameters for the header's shape.
  plan::CmpModel short_model = m;
  short_model.parameters.pop_back();
  plan::save_cmp_model(scratch("short.bin"), short_model);
  EXPECT_NE(expect_input_error([] { plan::load_cmp_model(scratch("short.bin")); }).find("array 'parameters'"),
            std::string::npos);
  // An even map.
  plan::CmpModel even = m;
  even.shape.fine_size = 14;
  even.parameters.assign(static_cast<size_t>(even.shape.parameter_count()), 0.0f);
  plan::save_cmp_model(scratch("even.bin"), even);
  EXPECT_NE(expect_input_error([] { plan::load_cmp_model(scratch("even.bin")); }).find("field 'size': must be odd"),
            std::string::npos);
  // The first CMP (one scale, not told its goal) is no longer read.
  std::ofstream(scratch("v1.bin")) << "";
  {
    plan::FloatArrayFile f;
    f.header = {{"format_version", 1}, {"kind", "cmp"}};
    f.arrays.emplace_back("parameters", std::vector<float>(3, 0.0f));
    plan::write_float_array_file(scratch("v1.bin"), std::string(plan::kCmpModelMagic), f);
  }
  EXPECT_NE(expect_input_error([] { plan::load_cmp_model(scratch("v1.bin")); })
                .find("field 'format_version': 1 is the single-scale CMP that was not told its goal"),
            std::string::npos);
  // Another model kind's file, and a missing one.
  std::ofstream(scratch("other.bin")) << "AOSNBV01 not a cmp model";
  EXPECT_NE(expect_input_error([] { plan::load_cmp_model(scratch("other.bin")); }).find(scratch("other.bin").string()),
            std::string::npos);
  EXPECT_NE(expect_input_error([] { plan::load_cmp_model(scratch("none.bin")); }).find("none.bin"), std::string::npos);
}

TEST(CmpConfigFile, TheShippedConfigIsTheDefaultAndBadKeysAreNamed) {
  const std::filesystem::path root = AOS_SOURCE_DIR;
  EXPECT_EQ(load_cmp_config(root / "configs" / "baselines" / "cmp.yaml").canonical(), CmpConfig{}.canonical());
  EXPECT_EQ(expect_input_error([] { parse_cmp_config("map: {size: 14}\n", "c.yaml"); }),
            "c.yaml: key 'map.size': must be odd (the agent is the centre cell), got 14");
  EXPECT_EQ(expect_input_error([] { parse_cmp_config("dagger: {round: 2}\n", "c.yaml"); }),
            "c.yaml: key 'dagger.round': unknown key");
  EXPECT_EQ(expect_input_error([] { parse_cmp_config("method: dqn\n", "c.yaml"); }),
            "c.yaml: key 'method': expected cmp, got 'dqn'");
}

TEST(CmpTraining, ATinyDaggerRunLearnsTheExpertAndIsDeterministic) {
  const benchmark::BenchmarkConfig bench;
  CmpTrainingOptions options;
  options.threads = 2;
  std::vector<std::string> lines;
  options.log = [&](const std::string& line) { lines.push_back(line); };
  const plan::CmpModel two = train_cmp(tiny_config(), bench, shipped_detector(), train_samples(), options);
  options.threads = 1;
  options.log = nullptr;
  const plan::CmpModel one = train_cmp(tiny_config(), bench, shipped_detector(), train_samples(), options);
  EXPECT_EQ(one.parameters, two.parameters);
  EXPECT_GT(one.states, 50);
  // The last epoch imitates the expert at twice chance (1 in 8) or better on its own data
  // (measured 29.8 % after two rounds of 12 roll-outs).
  ASSERT_FALSE(lines.empty());
  const std::string& last = lines.back();
  const double accuracy = std::stod(last.substr(last.find("accuracy ") + 9));
  EXPECT_GT(accuracy, 25.0) << last;
  // The policy acts with it, deterministically for a seed.
  auto model = std::make_shared<const plan::CmpModel>(one);
  auto run = [&](std::uint64_t seed) {
    plan::CmpPolicy policy(model, std::make_shared<detect::ObjectDetector>(shipped_detector()));
    const benchmark::Sample& s = train_samples()[5];
    sim::Env env;
    sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    policy.begin_episode(s.id, seed);
    std::vector<sim::Action> actions;
    for (int t = 1; t <= 12; ++t) {
      actions.push_back(policy.act(o, s.target, t));
      o = env.step(actions.back()).observation;
    }
    return actions;
  };
  EXPECT_EQ(run(3), run(3));
  // Bad inputs.
  std::vector<benchmark::Sample> val{benchmark::make_sample(bench, bench.splits[1], 0)};
  EXPECT_NE(expect_input_error([&] { train_cmp(tiny_config(), bench, shipped_detector(), val, {}); })
                .find("is not from the train split"),
            std::string::npos);
  std::vector<benchmark::Sample> boxes{train_samples()[0], train_samples()[1]};
  EXPECT_NE(expect_input_error([&] { train_cmp(tiny_config(), bench, shipped_detector(), boxes, {}); })
                .find("miss a category"),
            std::string::npos);
}

// The A2C stage: CSASR's reward, the same bytes on 1 and 2 threads, the critic's warm-up
// moving the critic alone, and a resumed run from its checkpoint.
TEST(CmpA2c, LearnsOnCsasrsRewardDeterministicallyAndResumes) {
  const PlannerConfig csasr = load_planner_config(std::filesystem::path(AOS_SOURCE_DIR) / "configs" / "planner.yaml");
  const RewardConfig r = cmp_a2c_reward();
  EXPECT_EQ(r.success_iou, csasr.reward.success_iou);
  EXPECT_EQ(r.cost_weight, csasr.reward.cost_weight);
  EXPECT_EQ(r.step_cost, csasr.reward.step_cost);
  EXPECT_EQ(r.timeout, csasr.reward.timeout);
  EXPECT_EQ(r.timeout_at, csasr.reward.timeout_at);
  EXPECT_EQ(r.max_steps, csasr.reward.max_steps);
  EXPECT_EQ(r.end_on, csasr.reward.end_on);
  EXPECT_EQ(r.goal, csasr.reward.goal);
  const CmpA2cConfig shipped = load_cmp_config(std::filesystem::path(AOS_SOURCE_DIR) / "configs" / "baselines" / "cmp.yaml").a2c;
  EXPECT_EQ(shipped.env_steps, csasr.a2c.env_steps);  // CSASR's budget
  EXPECT_EQ(shipped.gamma, csasr.a2c.gamma);

  const benchmark::BenchmarkConfig bench;
  const plan::CmpModel init = train_cmp(tiny_config(), bench, shipped_detector(), train_samples(), {});
  CmpA2cConfig c;
  c.envs = 3, c.rollout = 4, c.env_steps = 3 * 4 * 6, c.value_warmup_updates = 2, c.checkpoint_every = 0;
  CmpA2cOptions options;
  options.seed = 5;
  options.threads = 2;
  const plan::CmpModel two = train_cmp_a2c(c, init, shipped_detector(), train_samples(), options);
  options.threads = 1;
  const plan::CmpModel one = train_cmp_a2c(c, init, shipped_detector(), train_samples(), options);
  EXPECT_EQ(one.parameters, two.parameters);
  EXPECT_EQ(one.env_steps, 72);
  EXPECT_NE(one.parameters, init.parameters);
  // Warm-up only: the policy's parameters stay; the critic's output row and bias move.
  CmpA2cConfig warm = c;
  warm.env_steps = 3 * 4 * 2;
  const plan::CmpModel critic = train_cmp_a2c(warm, init, shipped_detector(), train_samples(), options);
  const plan::CmpNetwork<float> net(init.shape);
  const int offset = init.shape.coarse().parameter_count(), H = init.shape.fine().head_inputs();
  const int row = offset + net.fine().head_offset() + 8 * H, bias = offset + net.fine().head_bias_offset() + 8;
  int moved = 0;
  for (size_t k = 0; k < init.parameters.size(); ++k) {
    const bool is_critic = (static_cast<int>(k) >= row && static_cast<int>(k) < row + H) || static_cast<int>(k) == bias;
    if (!is_critic) {
      EXPECT_EQ(critic.parameters[k], init.parameters[k]) << "parameter " << k;
    }
    moved += is_critic && critic.parameters[k] != init.parameters[k];
  }
  EXPECT_GT(moved, 3);
  // A checkpoint after 4 of the 6 updates (mid-episode for some environments), then a
  // resumed run to the end of the budget: the uninterrupted run's bytes, on 2 threads too.
  CmpA2cConfig first = c;
  first.checkpoint_every = 2, first.env_steps = 3 * 4 * 4;
  options.checkpoint = scratch("a2c.ckpt").string();
  train_cmp_a2c(first, init, shipped_detector(), train_samples(), options);
  options.resume = true;
  options.threads = 2;
  const plan::CmpModel resumed = train_cmp_a2c(c, init, shipped_detector(), train_samples(), options);
  EXPECT_EQ(resumed.env_steps, 72);
  EXPECT_EQ(resumed.parameters, one.parameters);
  // With another detector the checkpoint is refused.
  CmpA2cOptions foreign = options;
  foreign.detector_model_hash = "0123456789abcdef";
  EXPECT_NE(expect_input_error([&] { train_cmp_a2c(c, init, shipped_detector(), train_samples(), foreign); })
                .find("field 'detector_model_hash': made with another detector"),
            std::string::npos);
  // A checkpoint of another config is refused.
  plan::CmpModel other = init;
  other.config_hash = "another";
  EXPECT_NE(expect_input_error([&] { train_cmp_a2c(c, other, shipped_detector(), train_samples(), options); })
                .find("field 'config_hash': the checkpoint was made with another config"),
            std::string::npos);
}

TEST(CmpMethod, IsARowOfTable2WithItsModelAndConfig) {
  const plan::Method& m = plan::find_method("cmp");
  EXPECT_EQ(m.policy, "cmp");
  EXPECT_EQ(m.planner_model, "baselines/cmp.bin");
  EXPECT_EQ(m.config, "configs/baselines/cmp.yaml");
  // The shipped model was trained with the shipped config and detector.
  const std::filesystem::path root = AOS_SOURCE_DIR;
  const plan::CmpModel shipped = plan::load_cmp_model(root / "models" / m.planner_model);
  EXPECT_EQ(shipped.config_hash, benchmark::hash_hex(load_cmp_config(root / m.config).canonical()));
  EXPECT_EQ(shipped.detector_model_hash, plan::file_hash(root / "models" / "detector.json"));
  EXPECT_EQ(shipped.shape, plan::cmp_shape(15, 3, 8, 10));
}

}  // namespace
}  // namespace aos::train
