// The planner's parts around the network: the model file (round trip, every corruption),
// the config (the YAML equals the defaults; bad keys), the observation features (a
// function of the observation bytes alone), the training environment's reward (paper
// Eq. 1-2), the imitation teacher (it reproduces the benchmark's oracle), and the policy.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/oracle_teacher.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/text_file.h"
#include "train/planner_config.h"
#include "src/plan/image_observation.h"
#include "src/plan/methods.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"
#include "train/planner_training.h"
#include "tests/planner_test_support.h"
#include "train/search_environment.h"

namespace aos::train {
namespace {

namespace fs = std::filesystem;

std::shared_ptr<const detect::DetectorModel> shipped_detector() {
  static auto model = std::make_shared<const detect::DetectorModel>(
      detect::read_detector_model(fs::path(AOS_SOURCE_DIR) / "models" / "detector.json"));
  return model;
}

PlannerConfig small_config() {
  PlannerConfig c;
  c.network.visual = 16, c.network.word = 8, c.network.hidden = 12, c.network.time = 4;
  return c;
}

using testing_support::expect_input_error;
using testing_support::scratch;

TEST(PlannerModelFile, RoundTripsBitForBit) {
  const plan::PlannerModel m = initial_planner_model(small_config(), "00112233aabbccdd");
  const fs::path path = scratch("m.bin");
  plan::save_planner_model(path, m);
  const plan::PlannerModel back = plan::load_planner_model(path);
  EXPECT_EQ(back.parameters, m.parameters);
  EXPECT_TRUE(back.shape == m.shape);
  EXPECT_EQ(back.detector_model_hash, "00112233aabbccdd");
  EXPECT_EQ(back.config_hash, m.config_hash);
  EXPECT_EQ(back.stage, "init");
  plan::save_planner_model(scratch("m2.bin"), back);
  EXPECT_EQ(read_text_file(path), read_text_file(scratch("m2.bin")));
}

// The streamed writer (arrays handed over in pieces, as the DQN replay buffer is) writes
// the format's bytes as docs/formats.md lays them out, the same as the whole-file overload.
TEST(PlannerModelFile, AStreamedWriteIsTheFormatsBytesAndReadsBack) {
  const std::vector<float> a = {1.0f, -2.5f, 3.25f}, b = {0.5f, 7.0f, 8.0f, 9.0f, -1.0f};
  const nlohmann::json header = {{"kind", "test"}, {"n", 2}};
  plan::FloatArraySource pieces{"b", b.size(), [&](const plan::FloatArraySource::Put& put) {
                                  put({b.data(), 2});
                                  put({b.data() + 2, 0});
                                  put({b.data() + 2, 3});
                                }};
  plan::write_float_array_file(scratch("streamed.bin"), "AOSPCKP1", header, {plan::float_array_view("a", a), pieces});
  plan::FloatArrayFile whole;
  whole.header = header;
  whole.arrays = {{"a", a}, {"b", b}};
  plan::write_float_array_file(scratch("whole.bin"), "AOSPCKP1", whole);
  const std::string bytes = read_text_file(scratch("streamed.bin"));
  EXPECT_EQ(bytes, read_text_file(scratch("whole.bin")));

  const std::string text = R"({"arrays":[{"count":3,"name":"a"},{"count":5,"name":"b"}],"kind":"test","n":2})";
  std::string expected = "AOSPCKP1";
  const std::uint64_t length = text.size();
  expected.append(reinterpret_cast<const char*>(&length), 8);
  expected += text;
  expected.append(reinterpret_cast<const char*>(a.data()), 12);
  expected.append(reinterpret_cast<const char*>(b.data()), 20);
  const std::uint64_t checksum = fnv1a_64(expected);
  expected.append(reinterpret_cast<const char*>(&checksum), 8);
  EXPECT_EQ(bytes, expected);

  const plan::FloatArrayFile back = plan::read_float_array_file(scratch("streamed.bin"), "AOSPCKP1");
  EXPECT_EQ(back.array("a", "t"), a);
  EXPECT_EQ(back.array("b", "t"), b);
  EXPECT_EQ(back.header, header);
}

// A2C's validation keeps its workers and its model copy between curve points: the same
// R@30 as a fresh evaluation, with the same objects the second time (nothing allocated
// anew), and the weights given at each call (updated in place).
TEST(ValidationCache, KeptWorkersGiveTheFreshEvaluationsRecall) {
  const auto& val = testing_support::every_category_train_samples();
  const plan::PlannerModel csasr = plan::load_planner_model(fs::path(AOS_SOURCE_DIR) / "models" / "planner.bin");
  const plan::PlannerModel asr = plan::load_planner_model(fs::path(AOS_SOURCE_DIR) / "models" / "asr.bin");
  ASSERT_TRUE(asr.shape == csasr.shape);
  const double fresh_csasr = validation_recall(csasr, shipped_detector(), val, 2);
  const double fresh_asr = validation_recall(asr, shipped_detector(), val, 2);
  ValidationCache cache;
  EXPECT_EQ(validation_recall(csasr, shipped_detector(), val, 2, &cache), fresh_csasr);
  ASSERT_EQ(cache.workers.size(), 2u);
  const void* worker = cache.workers[0].get();
  const float* weights = cache.model->parameters.data();
  EXPECT_EQ(validation_recall(asr, shipped_detector(), val, 2, &cache), fresh_asr);
  EXPECT_EQ(validation_recall(csasr, shipped_detector(), val, 2, &cache), fresh_csasr);
  EXPECT_EQ(cache.workers[0].get(), worker);
  EXPECT_EQ(cache.model->parameters.data(), weights);
}

TEST(PlannerModelFile, EveryCorruptionIsOneClearError) {
  const plan::PlannerModel m = initial_planner_model(small_config(), "00112233aabbccdd");
  const fs::path path = scratch("c.bin");
  plan::save_planner_model(path, m);
  const std::string bytes = read_text_file(path);
  auto write = [&](const std::string& b) { std::ofstream(path, std::ios::binary) << b; };
  const std::string p = path.string();
  write(bytes.substr(0, bytes.size() / 2));
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": checksum mismatch: the file is truncated or corrupted");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  write(flipped);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": checksum mismatch: the file is truncated or corrupted");
  write("AOSPLNR");
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }), p + ": too short to be a planner file (7 bytes)");
  write("{\"json\": \"model\"} and then some more bytes");
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": not a planner model (it does not start with 'AOSPLNR1')");
  // A checkpoint is not a model.
  plan::FloatArrayFile f;
  f.header = m.header();
  f.arrays.emplace_back("parameters", m.parameters);
  plan::write_float_array_file(path, "AOSPCKP1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": not a planner model: it is a planner checkpoint ('AOSPCKP1', not 'AOSPLNR1')");
  // A well-formed file with the wrong parameter count, version or shape.
  f.arrays[0].second.pop_back();
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_NE(expect_input_error([&] { plan::load_planner_model(path); }).find("the network's shape needs"), std::string::npos);
  f.arrays[0].second = m.parameters;
  f.header["format_version"] = 3;
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": field 'format_version': this build reads versions 1 to 2, got 3");
  f.header = m.header();
  f.header["network"]["actions"] = 7;
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }), p + ": field 'network.actions': must be 8 or 9, got 7");
  f.header = m.header();
  f.header["encoder_version"] = 7;
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }),
            p + ": field 'encoder_version': this build's observation features are versions 1 to 6, got 7");
  f.header = m.header();
  f.header["encoder_version"] = m.encoder_version == 2 ? 1 : 2;
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_NE(expect_input_error([&] { plan::load_planner_model(path); }).find(": field 'network.features': must be "),
            std::string::npos);
  f.header = m.header();
  f.header.erase("stage");
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }), p + ": field 'stage': missing or not a string");
  f.header = m.header();
  f.arrays[0].second[3] = NAN;
  plan::write_float_array_file(path, "AOSPLNR1", f);
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(path); }), p + ": array 'parameters' holds a non-finite value");
  EXPECT_EQ(expect_input_error([&] { plan::load_planner_model(scratch("missing.bin")); }),
            scratch("missing.bin").string() + ": cannot open for reading");
}

TEST(PlannerConfigTest, TheDefaultsAreThePapersAndTheShippedYamlDiffersInTwoA2cSettings) {
  const PlannerConfig paper;
  EXPECT_EQ(paper.network.visual, 512);
  EXPECT_EQ(paper.network.word, 512);
  EXPECT_EQ(paper.network.time, 32);
  EXPECT_EQ(paper.reward.max_steps, 100);
  EXPECT_EQ(paper.reward.timeout_at, 0);
  EXPECT_EQ(paper.reward.cost_weight, 1e-3);
  EXPECT_EQ(paper.a2c.gamma, 0.99);
  EXPECT_EQ(paper.a2c.entropy, 0.01);
  EXPECT_EQ(paper.a2c.value, 0.5);
  EXPECT_GE(paper.a2c.envs, 16);
  EXPECT_EQ(paper.encoder, plan::kDefaultEncoderVersion);
  EXPECT_EQ(load_planner_config(fs::path(AOS_SOURCE_DIR) / "configs" / "planner_paper.yaml").canonical(), paper.canonical());
  // configs/planner.yaml, the default planner's: the timeout at T = 30 and gamma 0.95
  // (chosen on val, docs/planner.md), everything else the paper's.
  PlannerConfig shipped = load_planner_config(fs::path(AOS_SOURCE_DIR) / "configs" / "planner.yaml");
  EXPECT_EQ(shipped.reward.timeout_at, 30);
  EXPECT_EQ(shipped.a2c.gamma, 0.95);
  shipped.reward.timeout_at = 0;
  shipped.a2c.gamma = 0.99;
  EXPECT_EQ(shipped.canonical(), paper.canonical());
}

TEST(PlannerConfigTest, TheShippedPlannersCarryTheirConfigsAndDetectorsHashes) {
  const fs::path root(AOS_SOURCE_DIR);
  const std::string detector_hash = plan::file_hash(root / "models" / "detector.json");
  const plan::PlannerModel m = plan::load_planner_model(root / "models" / "planner.bin");
  const PlannerConfig c = load_planner_config(root / "configs" / "planner.yaml");
  EXPECT_EQ(m.config_hash, benchmark::hash_hex(c.canonical()));
  EXPECT_EQ(m.stage, "a2c");
  EXPECT_EQ(m.env_steps, c.a2c.env_steps);
  EXPECT_EQ(m.detector_model_hash, detector_hash);
  // The pretrained planner it started from: the paper's config, the same detector.
  const plan::PlannerModel bc = plan::load_planner_model(root / "models" / "planner_bc.bin");
  EXPECT_EQ(bc.stage, "dagger");
  EXPECT_EQ(bc.config_hash, benchmark::hash_hex(load_planner_config(root / "configs" / "planner_paper.yaml").canonical()));
  EXPECT_EQ(bc.detector_model_hash, detector_hash);
}

// Every named method's config is the default planner's with its one setting changed, and
// the method's model (where shipped) carries that config's hash and the shipped detector's.
TEST(PlannerConfigTest, EachMethodsConfigChangesOneSettingOfTheDefaultsAndMatchesItsModel) {
  const fs::path root(AOS_SOURCE_DIR);
  const PlannerConfig csasr = load_planner_config(root / "configs" / "planner.yaml");
  const std::string detector_hash = plan::file_hash(root / "models" / "detector.json");
  int checked_models = 0;
  for (const plan::Method& method : plan::methods()) {
    if (method.policy == "dnn-rl" || method.policy == "dqn" || method.policy == "cmp") {  // configs of their own
      EXPECT_EQ(method.config, "configs/baselines/" + std::string(method.policy == "dnn-rl" ? "dnn_rl" : method.policy) + ".yaml");
      continue;
    }
    if (method.policy == "frontier") {  // its model file is its settings, chosen on val (no config)
      EXPECT_EQ(method.planner_model, "frontier.json");
      EXPECT_TRUE(method.config.empty());
      continue;
    }
    if (method.policy != "learned") {
      EXPECT_TRUE(method.planner_model.empty() && method.config.empty()) << method.name;
      continue;
    }
    SCOPED_TRACE(method.name);
    PlannerConfig c = load_planner_config(root / method.config);
    if (method.name == "asr") {
      EXPECT_EQ(c.reward.cost_weight, 0.0);
      c.reward.cost_weight = csasr.reward.cost_weight;
    } else if (method.name.rfind("lambda-", 0) == 0) {
      EXPECT_EQ(c.reward.cost_weight, std::stod(method.name.substr(7)));
      c.reward.cost_weight = csasr.reward.cost_weight;
    } else if (method.name == "nc-csasr") {
      EXPECT_TRUE(c.stop_action);
      EXPECT_EQ(method.stop, "policy");
      c.stop_action = false;
    } else if (method.name == "nav") {
      EXPECT_EQ(c.reward.goal, RewardGoal::kViewRegion);
      c.reward.goal = RewardGoal::kSearch;
    } else if (method.name == "td-rl") {
      // The target as an image through the observation's CNN.
      EXPECT_EQ(c.encoder, plan::kRgbImageEncoderVersion);
      EXPECT_EQ(c.target_images_per_category, 8);
      c.encoder = csasr.encoder, c.target_images_per_category = 0;
    } else if (method.name == "td-rl-features") {
      // The target as a view's features: the target-free features and the image branch.
      EXPECT_EQ(c.encoder, plan::kTargetFreeEncoderVersion);
      EXPECT_EQ(c.target_images_per_category, 8);
      c.encoder = csasr.encoder, c.target_images_per_category = 0;
    } else if (method.name == "csasr-cnn") {
      EXPECT_EQ(c.encoder, plan::kRgbImageEncoderVersion);  // the CNN over the RGB image
      c.encoder = csasr.encoder;
    } else if (method.name == "bc") {
      continue;  // the paper's config (TheDefaultsAreThePapersAndTheShippedYamlDiffersInTwoA2cSettings)
    }
    EXPECT_EQ(c.canonical(), csasr.canonical());
    const fs::path model_path = root / "models" / method.planner_model;
    if (!fs::exists(model_path)) continue;
    const plan::PlannerModel m = plan::load_planner_model(model_path);
    EXPECT_EQ(m.config_hash, benchmark::hash_hex(load_planner_config(root / method.config).canonical()));
    EXPECT_EQ(m.detector_model_hash, detector_hash);
    EXPECT_EQ(m.stop_action, method.stop == "policy");
    ++checked_models;
  }
  EXPECT_GE(checked_models, 3);  // csasr, gt-csasr and lambda-1e-3 share planner.bin
}

TEST(PlannerConfigTest, BadKeysAndValuesNameTheKey) {
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {envz: 3}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.envz': unknown key");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {[1]: 3}\n", "p.yaml"); }),
            "p.yaml: key 'a2c': a key that is not a name (a list or a mapping)");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {gamma: 1.5}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.gamma': must be in [0, 1], got 1.5");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {envs: 16, chunks: 3}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.chunks': must divide a2c.envs (16), got 3");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {optimizer: {method: sgd}}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.optimizer.method': expected adam or rmsprop, got 'sgd'");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("network: {hidden: many}\n", "p.yaml"); }),
            "p.yaml: key 'network.hidden': expected a integer");
  EXPECT_NE(expect_input_error([] { parse_planner_config("a2c: [1, 2\n", "p.yaml"); }).find("p.yaml:"), std::string::npos);
  EXPECT_EQ(parse_planner_config("stop_action: true\n", "p.yaml").shape().actions, 9);
  EXPECT_EQ(parse_planner_config("encoder: 1\n", "p.yaml").shape().features, 72);
  EXPECT_EQ(parse_planner_config("encoder: 2\n", "p.yaml").shape().features, 104);
  EXPECT_EQ(parse_planner_config("", "p.yaml").shape().features, 72);
  EXPECT_EQ(expect_input_error([] { parse_planner_config("encoder: 7\n", "p.yaml"); }),
            "p.yaml: key 'encoder': must be in 1..6, got 7");
  // reward.end_on: the default keeps the canonical text (and the shipped models' hashes).
  EXPECT_EQ(parse_planner_config("reward: {end_on: truth}\n", "p.yaml").canonical(), PlannerConfig{}.canonical());
  const PlannerConfig controller = parse_planner_config("reward: {end_on: controller}\n", "p.yaml");
  EXPECT_EQ(controller.reward.end_on, EpisodeEnd::kController);
  EXPECT_NE(controller.canonical().find(" end_on=controller"), std::string::npos);
  EXPECT_EQ(parse_planner_config("reward: {timeout_at: 0}\n", "p.yaml").canonical(), PlannerConfig{}.canonical());
  EXPECT_NE(parse_planner_config("reward: {timeout_at: 30}\n", "p.yaml").canonical().find(" timeout_at=30"),
            std::string::npos);
  // reward.goal: search (the default) keeps the canonical text; navigation names its settings.
  EXPECT_EQ(parse_planner_config("reward: {goal: search}\n", "p.yaml").canonical(), PlannerConfig{}.canonical());
  EXPECT_NE(parse_planner_config("reward: {goal: navigation}\n", "p.yaml").canonical().find(
                " goal=navigation nav_distance=1.5 nav_visible=0.002 nav_reward=1"),
            std::string::npos);
  EXPECT_EQ(expect_input_error([] { parse_planner_config("reward: {goal: find}\n", "p.yaml"); }),
            "p.yaml: key 'reward.goal': expected search, navigation or view_region, got 'find'");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("reward: {goal: navigation, end_on: controller}\n", "p.yaml"); }),
            "p.yaml: key 'reward.end_on': 'controller' cannot be used with goal: navigation or view_region (reaching the "
            "target ends the episode)");
  EXPECT_NE(parse_planner_config("reward: {goal: view_region}\n", "p.yaml").canonical().find(
                " goal=view_region view_min_range=0.5 view_max_range=2.5 view_visible=0.40000000000000002 nav_reward=1"),
            std::string::npos);
  EXPECT_EQ(expect_input_error([] { parse_planner_config("reward: {timeout_at: 101}\n", "p.yaml"); }),
            "p.yaml: key 'reward.timeout_at': must be at most reward.max_steps (100), got 101");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("reward: {end_on: gt}\n", "p.yaml"); }),
            "p.yaml: key 'reward.end_on': expected truth or controller, got 'gt'");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("stop_action: true\nreward: {end_on: controller}\n", "p.yaml"); }),
            "p.yaml: key 'reward.end_on': 'controller' cannot be used with stop_action: true (the planner's Stop ends "
            "the episode)");
}

benchmark::Sample train_sample(int index) {
  const benchmark::BenchmarkConfig config;
  return benchmark::make_sample(config, config.splits[0], index);
}

TEST(PlannerConfigTest, CategoryWeightsAreAMapByNameAndUniformKeepsTheHash) {
  const PlannerConfig c = parse_planner_config("a2c: {category_weights: {Statue: 2, WateringCan: 1.5}}\n", "p.yaml");
  EXPECT_EQ(c.a2c.category_weights, (std::array<double, 6>{1, 1, 1, 1.5, 1, 2}));  // target_categories() order
  EXPECT_NE(c.canonical().find(" category_weights=1,1,1,1.5,1,2 optimizer"), std::string::npos) << c.canonical();
  EXPECT_EQ(parse_planner_config("a2c: {category_weights: {Box: 1}}\n", "p.yaml").canonical(),
            PlannerConfig{}.canonical());
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {category_weights: {Statues: 2}}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.category_weights.Statues': unknown key");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {category_weights: {Box: 0}}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.category_weights.Box': must be in [0.001, 1000], got 0");
  EXPECT_EQ(expect_input_error([] { parse_planner_config("a2c: {category_weights: [1, 2]}\n", "p.yaml"); }),
            "p.yaml: key 'a2c.category_weights': expected a mapping");
}

TEST(ObservationFeatures, DependOnTheObservationBytesAlone) {
  const benchmark::Sample s = train_sample(3);
  std::vector<std::uint8_t> rgb;
  std::vector<float> depth;
  sim::Observation copy;
  plan::EncodedObservation direct;
  plan::AgentMemory memory;
  {
    sim::Env env;
    const sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    memory.begin(o.pose);
    detect::ObjectDetector detector(shipped_detector());
    detector.analyse(o);
    const auto detection = detector.detect_in_analysed(s.target);
    memory.record(o, detection);
    plan::encode_observation(o, detector, detection, s.target, memory, 2, direct);
    rgb.assign(o.rgb.begin(), o.rgb.end());
    depth.assign(o.depth.begin(), o.depth.end());
    copy = o;
  }  // the scene and its ground truth are gone
  copy.rgb = rgb;
  copy.depth = depth;
  detect::ObjectDetector fresh(shipped_detector());
  fresh.analyse(copy);
  plan::EncodedObservation again;
  plan::AgentMemory memory_again;
  memory_again.begin(copy.pose);
  const auto detection_again = fresh.detect_in_analysed(s.target);
  memory_again.record(copy, detection_again);
  plan::encode_observation(copy, fresh, detection_again, s.target, memory_again, 2, again);
  EXPECT_EQ(direct, again);
  EXPECT_EQ(memory.map, memory_again.map);
  // Version 1 is the first 72 features of version 2, the rest zero.
  plan::EncodedObservation v1;
  plan::encode_observation(copy, fresh, detection_again, s.target, memory_again, 1, v1);
  EXPECT_EQ(v1.head<72>(), direct.head<72>());
  EXPECT_EQ(v1.tail<plan::kMaxEncoderFeatureCount - 72>().squaredNorm(), 0.0f);
  EXPECT_EQ(plan::encoder_feature_count(1), 72);
  EXPECT_EQ(plan::encoder_feature_count(2), 104);
  EXPECT_EQ(plan::encoder_feature_count(3), plan::kMaxEncoderFeatureCount);
  EXPECT_EQ(plan::encoder_feature_count(4), 84);
  EXPECT_EQ(plan::encoder_feature_count(5), 3 * 64 * 64);
  EXPECT_EQ(plan::encoder_feature_count(6), 4 * 64 * 64);
  EXPECT_THROW(plan::encoder_feature_count(7), InputError);
  // Version 4 is version 1 and the surfaces.
  plan::EncodedObservation v4;
  plan::encode_observation(copy, fresh, detection_again, s.target, memory_again, 4, v4);
  EXPECT_EQ(v4.head<72>(), v1.head<72>());
  EXPECT_EQ(v4.tail<plan::kMaxEncoderFeatureCount - 84>().squaredNorm(), 0.0f);
  // Version 3 (TD-RL's) knows nothing of the target: the same for every target and every
  // detection; its grid for the target's class is version 1's target grid, and its depth and
  // agent parts are version 1's.
  plan::EncodedObservation v3, v3_other;
  plan::encode_observation(copy, fresh, detection_again, s.target, memory_again, 3, v3);
  const sim::Category other = s.target == sim::Category::kBox ? sim::Category::kStatue : sim::Category::kBox;
  plan::encode_observation(copy, fresh, std::nullopt, other, memory_again, 3, v3_other);
  EXPECT_EQ(v3, v3_other);
  const int c = detect::class_index(s.target);
  EXPECT_EQ(v3.segment<16>(16 * c), v1.head<16>());
  EXPECT_EQ(v3.segment<24>(96), v1.segment<24>(30));
  EXPECT_EQ(v3.segment<18>(120), v1.segment<18>(54));
  EXPECT_GT(v3.head<96>().maxCoeff(), 0.0f);
  // Layout: one horizon, "no action yet", no displacement, probabilities and depths in range.
  EXPECT_EQ(direct.segment<4>(54).sum(), 1.0f);
  EXPECT_EQ(direct[58 + 8], 1.0f);
  EXPECT_EQ(direct[68], 0.0f);
  EXPECT_EQ(direct[71], 1.0f);
  EXPECT_GE(direct.head<22>().minCoeff(), 0.0f);
  EXPECT_LE(direct.head<22>().maxCoeff(), 1.0f);
  EXPECT_GE(direct.segment<24>(30).minCoeff(), 0.0f);
  EXPECT_LE(direct.segment<24>(30).maxCoeff(), 1.0f);
}

// The map marks what the depth frame shows: cells in front of the camera, nothing behind.
TEST(SpatialMemory, RecordsTheFloorInViewAndNothingBehind) {
  const benchmark::Sample s = train_sample(7);
  sim::Env env;
  const sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  plan::AgentMemory m;
  m.begin(o.pose);
  m.record(o, std::nullopt);
  const double yaw = o.pose.yaw_deg * 3.14159265358979323846 / 180.0;
  int floor_cells = 0;
  constexpr int N = plan::AgentMemory::kMapCells;
  for (int iz = 0; iz < N; ++iz) {
    for (int ix = 0; ix < N; ++ix) {
      const std::uint8_t c = m.map[static_cast<size_t>(iz * N + ix)];
      const double dx = (ix - N / 2) * plan::AgentMemory::kCellM, dz = (iz - N / 2) * plan::AgentMemory::kCellM;
      const double ahead = std::sin(yaw) * dx + std::cos(yaw) * dz, right = -std::cos(yaw) * dx + std::sin(yaw) * dz;
      // In front of the camera, up to a cell's half-diagonal.
      if (c != 0) {
        EXPECT_GE(ahead, -0.18) << "cell " << ix << "," << iz << " behind the camera (right " << right << ")";
      }
      if (c & plan::AgentMemory::kFloor) ++floor_cells;
    }
  }
  EXPECT_GT(floor_cells, 3);
  EXPECT_EQ(m.cells_visited, 1);
  EXPECT_EQ(m.visits[static_cast<size_t>(m.cell_of(o.pose.x, o.pose.z))], 1);
  EXPECT_EQ(m.cell_of(o.pose.x, o.pose.z), (N / 2) * N + N / 2);
  EXPECT_EQ(m.cell_of(o.pose.x + 0.25, o.pose.z), (N / 2) * N + N / 2 + 1);
  EXPECT_EQ(m.cell_of(o.pose.x + 100.0, o.pose.z), -1);
}

// The map features on a hand-made memory: the half-plane ahead of a yaw-0 agent (+z) seen
// as floor; read facing it and facing away.
TEST(SpatialMemory, SectorFeaturesOnAKnownMap) {
  plan::AgentMemory m;
  m.begin(sim::AgentPose{1.0, 2.0, 0.0, 0});
  constexpr int N = plan::AgentMemory::kMapCells;
  for (int iz = N / 2 + 1; iz < N; ++iz) {
    for (int ix = 0; ix < N; ++ix) m.map[static_cast<size_t>(iz * N + ix)] = plan::AgentMemory::kSeen | plan::AgentMemory::kFloor;
  }
  m.visits[static_cast<size_t>(m.cell_of(1.0, 2.0))] = 2;
  m.cells_visited = 1;
  m.target_seen = true;
  m.target_probability = 0.7f;
  m.target_confidence = 0.4f;
  m.target_x = 0.0, m.target_z = 3.0;  // 1 m ahead, 1 m to the right (right is -x at yaw 0)

  sim::Env env;  // only for a frame of the right size; the map features read the memory
  const benchmark::Sample s = train_sample(7);
  sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  detect::ObjectDetector detector(shipped_detector());
  detector.analyse(o);
  o.pose = sim::AgentPose{1.0, 2.0, 0.0, 0};
  plan::EncodedObservation x;
  plan::encode_observation(o, detector, std::nullopt, s.target, m, 2, x);
  for (int ring = 0; ring < 2; ++ring) {
    EXPECT_EQ(x[72 + 8 * ring + 0], 1.0f);  // ahead: all seen
    EXPECT_EQ(x[72 + 8 * ring + 1], 1.0f);
    EXPECT_EQ(x[72 + 8 * ring + 7], 1.0f);
    EXPECT_EQ(x[72 + 8 * ring + 3], 0.0f);  // behind: nothing
    EXPECT_EQ(x[72 + 8 * ring + 4], 0.0f);
    EXPECT_EQ(x[72 + 8 * ring + 5], 0.0f);
    EXPECT_GT(x[72 + 8 * ring + 2], 0.3f);  // the sides: about half
    EXPECT_LT(x[72 + 8 * ring + 2], 0.7f);
  }
  EXPECT_EQ(x[88 + 0], 1.0f);  // free ahead
  EXPECT_EQ(x[88 + 4], 0.0f);
  EXPECT_FLOAT_EQ(x[96], 2.0f / 8.0f);
  EXPECT_FLOAT_EQ(x[97], 1.0f / 64.0f);
  EXPECT_EQ(x[98], 1.0f);
  EXPECT_FLOAT_EQ(x[99], 0.7f);
  EXPECT_FLOAT_EQ(x[100], 0.4f);
  EXPECT_NEAR(x[101], std::sqrt(0.5), 1e-6);  // to the right
  EXPECT_NEAR(x[102], std::sqrt(0.5), 1e-6);  // and ahead
  EXPECT_NEAR(x[103], std::sqrt(2.0) / 5.0, 1e-6);

  o.pose.yaw_deg = 180.0;  // facing away: the seen half-plane is behind
  plan::encode_observation(o, detector, std::nullopt, s.target, m, 2, x);
  EXPECT_EQ(x[72 + 4], 1.0f);
  EXPECT_EQ(x[72 + 0], 0.0f);
  EXPECT_NEAR(x[101], -std::sqrt(0.5), 1e-6);  // now to the left
  EXPECT_NEAR(x[102], -std::sqrt(0.5), 1e-6);  // and behind
}

// Version 4's surfaces on a hand-made depth image: a camera 1.5 m up, pitched 30 deg down,
// sees a table top at 0.75 m in the first column band, a shelf at 1.2 m in the second, a
// wall 2 m ahead in the third, and nothing in the fourth.
TEST(RaisedSurfaces, LevelSurfacesByHeightAndRangeOnAKnownDepthImage) {
  sim::Env env;  // a frame of the right size and intrinsics
  const benchmark::Sample s = train_sample(7);
  sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  detect::ObjectDetector detector(shipped_detector());
  detector.analyse(o);
  const double pitch = 30.0 * 3.14159265358979323846 / 180.0;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(-1, 0, 0);                                 // image right
  R.col(1) = Eigen::Vector3d(0, -std::cos(pitch), -std::sin(pitch));  // image down
  R.col(2) = Eigen::Vector3d(0, -std::sin(pitch), std::cos(pitch));   // forward
  o.X_WC = Eigen::Isometry3d::Identity();
  o.X_WC.linear() = R;
  o.X_WC.translation() = Eigen::Vector3d(0, 1.5, 0);
  const int W = o.width, H = o.height;
  const double f = o.intrinsics.focal_px();
  std::vector<float> depth_image(static_cast<size_t>(W) * static_cast<size_t>(H), 0.0f);
  auto ray = [&](int u, int v) { return Eigen::Vector3d(((u + 0.5 - 0.5 * W) / f) * R.col(0) + ((v + 0.5 - 0.5 * H) / f) * R.col(1) + R.col(2)); };
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const int band = u * 4 / W;
      const Eigen::Vector3d d = ray(u, v);
      double depth = 0.0;
      if (band <= 1 && d.y() < 0.0) depth = ((band == 0 ? 0.75 : 1.2) - 1.5) / d.y();  // level planes
      if (band == 2) depth = 2.0 / d.z();                                               // the wall z = 2
      depth_image[static_cast<size_t>(v * W + u)] = static_cast<float>(depth);
    }
  }
  o.depth = depth_image;
  plan::AgentMemory m;
  m.begin(o.pose);
  plan::EncodedObservation x;
  plan::encode_observation(o, detector, std::nullopt, s.target, m, 4, x);
  EXPECT_GT(x[72 + 0], 0.3f);  // the table top, low
  EXPECT_EQ(x[76 + 0], 0.0f);
  EXPECT_EQ(x[72 + 1], 0.0f);  // the shelf, high
  EXPECT_GT(x[76 + 1], 0.3f);
  for (int b : {2, 3}) {       // a wall and no depth: no level surface
    EXPECT_EQ(x[72 + b], 0.0f) << b;
    EXPECT_EQ(x[76 + b], 0.0f) << b;
    EXPECT_EQ(x[80 + b], 1.0f) << b;
  }
  // The nearest level pixel of each plane's band: the sampled row above the lowest one
  // (the lowest has no sample below it), in the band's sampled column nearest the centre.
  for (int b : {0, 1}) {
    double nearest = 1e9;
    for (int u = 2; u < W; u += 5) {
      if (u * 4 / W != b) continue;
      int v_low = 2;
      while (v_low + 5 < H) v_low += 5;
      const Eigen::Vector3d p = o.X_WC.translation() + (((b == 0 ? 0.75 : 1.2) - 1.5) / ray(u, v_low - 5).y()) * ray(u, v_low - 5);
      nearest = std::min(nearest, std::hypot(p.x(), p.z()));
    }
    EXPECT_NEAR(x[80 + b], nearest / 5.0, 1e-6) << b;
  }
}

TEST(SearchEnvironmentTest, RewardIsThePapersAlongTheOraclePath) {
  const benchmark::Sample s = train_sample(5);
  RewardConfig reward;
  SearchEnvironment env(shipped_detector(), reward, false);
  env.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  const float cost = static_cast<float>(reward.cost_weight * reward.step_cost);
  bool ended = false;
  for (const sim::Action a : s.oracle_actions) {
    const SearchStep st = env.step(static_cast<int>(a));
    if (st.done) {
      ASSERT_TRUE(st.success);
      EXPECT_GT(env.current_iou(), 0.25);
      EXPECT_EQ(st.reward, cost + static_cast<float>(env.current_iou() / 0.5 + 0.5));
      ended = true;
      break;
    }
    EXPECT_EQ(st.reward, cost);
    EXPECT_LE(env.current_iou(), 0.25);
  }
  // T_max: with an unreachable success threshold, the episode ends at max_steps with -1.
  reward.success_iou = 1.5;
  reward.max_steps = 4;
  SearchEnvironment never(shipped_detector(), reward, false);
  never.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  for (int t = 1; t <= 4; ++t) {
    const SearchStep st = never.step(static_cast<int>(sim::Action::kRotateLeft));
    EXPECT_EQ(st.done, t == 4);
    EXPECT_EQ(st.reward, t == 4 ? cost - 1.0f : cost);
  }
  // reward.timeout_at: the timeout comes earlier than T_max.
  reward.max_steps = 100;
  reward.timeout_at = 3;
  SearchEnvironment shorter(shipped_detector(), reward, false);
  shorter.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  for (int t = 1; t <= 3; ++t) {
    const SearchStep st = shorter.step(static_cast<int>(sim::Action::kRotateLeft));
    EXPECT_EQ(st.done, t == 3);
    EXPECT_EQ(st.reward, t == 3 ? cost - 1.0f : cost);
  }
  (void)ended;
}

TEST(SearchEnvironmentTest, TheStopActionIsRewardedByTheDetectionsIou) {
  const benchmark::Sample s = train_sample(5);
  RewardConfig reward;
  SearchEnvironment env(shipped_detector(), reward, true);
  env.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  const float cost = static_cast<float>(reward.cost_weight * reward.step_cost);
  // Moving never ends an episode by itself with the stop action, even at a good view.
  for (const sim::Action a : s.oracle_actions) {
    const SearchStep st = env.step(static_cast<int>(a));
    EXPECT_FALSE(st.done);
    EXPECT_EQ(st.reward, cost);
  }
  const double iou = env.current_iou();
  const SearchStep stop = env.step(8);
  EXPECT_TRUE(stop.done);
  EXPECT_EQ(stop.success, iou > 0.25);
  EXPECT_EQ(stop.reward, cost + static_cast<float>(iou > 0.25 ? iou / 0.5 + 0.5 : reward.wrong_stop));
}

TEST(SearchEnvironmentTest, EndOnControllerEndsWhereTheControllerStopsRightOrWrong) {
  RewardConfig truth_rule, controller_rule;
  controller_rule.end_on = EpisodeEnd::kController;
  const float cost = static_cast<float>(truth_rule.cost_weight * truth_rule.step_cost);
  int controller_successes = 0, wrong_stops = 0;
  for (int index = 0; index < 40; ++index) {
    const benchmark::Sample s = train_sample(index);
    const EpisodeStart start{sim::SceneSpec{s.room, s.seed, s.target}, s.start};
    SearchEnvironment truth(shipped_detector(), truth_rule, false);
    SearchEnvironment controller(shipped_detector(), controller_rule, false);
    truth.reset(start);
    controller.reset(start);
    EXPECT_EQ(truth.search_is_over(), truth.current_iou() > 0.25);
    EXPECT_EQ(controller.search_is_over(), controller.controller_stops());
    // The stored oracle path, then turning on the spot: both rules see the same frames.
    bool truth_done = false;
    for (int t = 0; t < 16; ++t) {
      const int a = t < static_cast<int>(s.oracle_actions.size()) ? static_cast<int>(s.oracle_actions[static_cast<size_t>(t)])
                                                                 : static_cast<int>(sim::Action::kRotateLeft);
      const SearchStep st = controller.step(a);
      if (!truth_done) {
        const SearchStep tt = truth.step(a);
        truth_done = tt.done;
        ASSERT_EQ(truth.current_iou(), controller.current_iou());
        EXPECT_EQ(tt.done, truth.current_iou() > 0.25 || t + 1 == truth_rule.max_steps);
      }
      EXPECT_EQ(st.done, controller.controller_stops()) << s.id << " t " << t;
      if (!st.done) {
        EXPECT_EQ(st.reward, cost);
        continue;
      }
      const double iou = controller.current_iou();
      EXPECT_EQ(st.success, iou > 0.25);
      EXPECT_EQ(st.reward, cost + static_cast<float>(iou > 0.25 ? iou / 0.5 + 0.5 : controller_rule.wrong_stop));
      (st.success ? controller_successes : wrong_stops) += 1;
      break;
    }
  }
  // Along oracle paths the controller mostly stops right (37 of these 40), and both
  // branches of the stop's reward are exercised (one wrong stop).
  EXPECT_GE(controller_successes, 30);
  EXPECT_GE(wrong_stops, 1);
}

// reward.goal navigation (the Nav baseline): an episode ends, paid nav_reward, at the first
// view within nav_distance of the target's centre with at least nav_visible of the frame on
// it, computed here from the ground truth independently; the detector's IoU plays no part.
TEST(SearchEnvironmentTest, NavigationEndsAtTheFirstViewThatReachesTheTarget) {
  RewardConfig nav;
  nav.goal = RewardGoal::kNavigation;
  const float cost = static_cast<float>(nav.cost_weight * nav.step_cost);
  int reached = 0, reached_without_box = 0;
  for (int index = 0; index < 30; ++index) {
    const benchmark::Sample s = train_sample(index);
    SearchEnvironment env(shipped_detector(), nav, false);
    env.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
    auto reaches = [&] {
      const sim::Env& e = env.env();
      const Eigen::Vector3d c = sim::EnvGroundTruth::target(e).box.center;
      const Eigen::Vector3d eye = sim::camera_pose_of(e.pose(), e.options().agent).translation();
      const auto ids = sim::EnvGroundTruth::instance_image(e);
      const long on = std::count(ids.begin(), ids.end(), sim::EnvGroundTruth::scene(e).target_instance);
      return std::hypot(c.x() - eye.x(), c.z() - eye.z()) <= 1.5 && on > 0 && on >= 0.002 * ids.size();
    };
    ASSERT_EQ(env.search_is_over(), reaches());
    for (int t = 0; t < 20; ++t) {
      const int a = t < static_cast<int>(s.oracle_actions.size()) ? static_cast<int>(s.oracle_actions[static_cast<size_t>(t)])
                                                                 : static_cast<int>(sim::Action::kMoveAhead);
      const SearchStep st = env.step(a);
      ASSERT_EQ(env.target_reached(), reaches()) << s.id << " t " << t;
      EXPECT_EQ(st.done, env.target_reached() || t + 1 == nav.max_steps);
      if (!st.done) {
        EXPECT_EQ(st.reward, cost);
        continue;
      }
      EXPECT_TRUE(st.success);
      EXPECT_EQ(st.reward, cost + 1.0f);
      ++reached;
      reached_without_box += env.current_iou() <= 0.25;
      break;
    }
  }
  EXPECT_GE(reached, 10);
  EXPECT_GE(reached_without_box, 1);  // reaching is not finding the box
}

// reward.goal view_region (Nav under the protocol): an episode ends, paid nav_reward, at the
// first pose of the benchmark's good view (the oracle's goal test: 0.5-2.5 m from the
// target's centre, at least 40 % of it visible), computed here with the oracle's own goal
// test; the oracle's path ends in one.
TEST(SearchEnvironmentTest, ViewRegionEndsAtTheFirstGoodViewOfTheTarget) {
  RewardConfig goal;
  goal.goal = RewardGoal::kViewRegion;
  const benchmark::OracleOptions oracle;
  EXPECT_EQ(goal.view_min_range, oracle.min_range_m);
  EXPECT_EQ(goal.view_max_range, oracle.max_range_m);
  EXPECT_EQ(goal.view_visible, oracle.min_visible_fraction);
  int reached = 0;
  for (int index = 0; index < 20; ++index) {
    const benchmark::Sample s = train_sample(index);
    SearchEnvironment env(shipped_detector(), goal, false);
    env.reset(EpisodeStart{s.scene_spec(), s.start});
    const sim::TargetViews views(sim::EnvGroundTruth::scene(env.env()), env.env().options().camera);
    auto reaches = [&] {
      const Eigen::Vector3d c = sim::EnvGroundTruth::target(env.env()).box.center;
      const sim::AgentPose& p = env.env().pose();
      const double range = std::hypot(c.x() - p.x, c.z() - p.z);
      return range >= 0.5 && range <= 2.5 && views.visible_fraction(p) >= 0.4;
    };
    ASSERT_EQ(env.search_is_over(), reaches());
    if (env.search_is_over()) continue;
    for (size_t t = 0; t < s.oracle_actions.size(); ++t) {
      const SearchStep st = env.step(static_cast<int>(s.oracle_actions[t]));
      ASSERT_EQ(env.target_reached(), reaches()) << s.id << " t " << t;
      if (st.done) {
        EXPECT_TRUE(st.success);
        EXPECT_EQ(st.reward, static_cast<float>(goal.cost_weight * goal.step_cost) + 1.0f);
        ++reached;
        break;
      }
    }
  }
  EXPECT_GE(reached, 15);  // the oracle's paths end at a good view
}

TEST(EpisodeSamplerTest, EqualWeightsDrawAsTheUniformSamplerAndWeightsSetTheCategoryMix) {
  std::vector<benchmark::Sample> train;
  for (int i = 0; i < 6; ++i) train.push_back(train_sample(20 * i));  // one of each category
  const EpisodeSampler uniform(train), doubled(train, {2, 2, 2, 2, 2, 2});
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    const EpisodeStart a = uniform.draw(seed).first, b = doubled.draw(seed).first;
    EXPECT_EQ(a.scene.seed, b.scene.seed);
    EXPECT_EQ(a.start.x, b.start.x);
    EXPECT_EQ(a.start.yaw_deg, b.start.yaw_deg);
  }
  // Statue (the last of target_categories()) at weight 9 against 1 for the other five:
  // 9/14 of the draws.
  const EpisodeSampler statues(train, {1, 1, 1, 1, 1, 9});
  int statue = 0, n = 280;
  for (int seed = 0; seed < n; ++seed) statue += statues.draw(static_cast<std::uint64_t>(seed)).first.scene.target == sim::Category::kStatue;
  EXPECT_NEAR(static_cast<double>(statue) / n, 9.0 / 14.0, 0.09);  // 3 standard deviations
}

TEST(SearchEnvironmentTest, ARefusedActionKeepsTheFrameAndFlagsTheFeatures) {
  const benchmark::Sample s = train_sample(7);
  SearchEnvironment env(shipped_detector(), RewardConfig{}, false);
  env.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  // Looking up past -30 deg is refused at the latest on the third try.
  SearchStep st;
  for (int k = 0; k < 3 && !st.refused; ++k) st = env.step(static_cast<int>(sim::Action::kLookUp));
  ASSERT_TRUE(st.refused);
  EXPECT_EQ(env.features()[67], 1.0f);
  EXPECT_EQ(env.features()[58 + static_cast<int>(sim::Action::kLookUp)], 1.0f);
  EXPECT_EQ(env.pose().horizon_deg, -30);
}

TEST(OracleTeacherTest, ReproducesTheBenchmarksOracleLength) {
  const benchmark::BenchmarkConfig config;
  for (const int index : {2, 9}) {
    const benchmark::Sample s = train_sample(index);
    const benchmark::OracleTeacher teacher(config, s);
    const auto path = teacher.shortest(s.start);
    ASSERT_TRUE(path.has_value());
    EXPECT_EQ(static_cast<int>(path->size()), s.oracle_length) << s.id;
    // Walking the stored oracle path, every step's expert action keeps it shortest, and
    // the final pose is a goal (no action).
    sim::Env env;
    env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    for (size_t k = 0; k < s.oracle_actions.size(); ++k) {
      const auto rest = teacher.shortest(env.pose());
      ASSERT_TRUE(rest.has_value());
      EXPECT_EQ(rest->size(), s.oracle_actions.size() - k);
      env.step(s.oracle_actions[k]);
    }
    EXPECT_FALSE(teacher.next_action(env.pose()).has_value());
  }
}

TEST(PlannerModelFile, AStopActionCanBeAddedToAPretrainedModel) {
  const plan::PlannerModel m = initial_planner_model(small_config(), "x");
  const plan::PlannerModel nc = with_stop_action(m);
  EXPECT_TRUE(nc.stop_action);
  EXPECT_EQ(nc.shape.actions, 9);
  // The eight actions' logits are unchanged; Stop's is the bias.
  const Eigen::VectorXf x = Eigen::VectorXf::LinSpaced(m.shape.features, -1.0f, 1.0f);
  const int target = 1, time = 2;
  const std::uint8_t reset = 1;
  plan::PlannerNetwork<float> a(m.shape, 1, 1), b(nc.shape, 1, 1);
  a.begin_segment_zero();
  b.begin_segment_zero();
  a.forward_step(m.parameters.data(), 0, x, &target, &time, &reset);
  b.forward_step(nc.parameters.data(), 0, x, &target, &time, &reset);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(a.logits(0)(k, 0), b.logits(0)(k, 0));
  EXPECT_EQ(b.logits(0)(8, 0), -2.5f);
  EXPECT_EQ(a.values(0)(0, 0), b.values(0)(0, 0));
  EXPECT_EQ(expect_input_error([&] { with_stop_action(nc); }), "--init: the model already has a stop action");
}

TEST(PlannerPolicyTest, ChooseActionSamplesTheSoftmaxAndGreedyTakesTheArgmax) {
  const float logits[4] = {0.0f, std::log(2.0f), std::log(3.0f), std::log(4.0f)};  // p = 0.1 .. 0.4
  EXPECT_EQ(plan::choose_action(logits, 4, 0.999, true), 3);
  int counts[4] = {0, 0, 0, 0};
  const int n = 10000;
  for (int k = 0; k < n; ++k) ++counts[plan::choose_action(logits, 4, (k + 0.5) / n, false)];
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(counts[a] / static_cast<double>(n), 0.1 * (a + 1), 1e-3);
  // Temperature 1/2 squares the odds: p proportional to 1, 4, 9, 16 (sum 30).
  int sharp[4] = {0, 0, 0, 0};
  for (int k = 0; k < n; ++k) ++sharp[plan::choose_action(logits, 4, (k + 0.5) / n, false, 0.5)];
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(sharp[a] / static_cast<double>(n), (a + 1) * (a + 1) / 30.0, 1e-3);
  // Temperature 1 is the plain softmax, draw for draw.
  for (int k = 0; k < 100; ++k) {
    const double u = (k + 0.25) / 100;
    EXPECT_EQ(plan::choose_action(logits, 4, u, false, 1.0), plan::choose_action(logits, 4, u, false));
  }
}

TEST(PlannerPolicyTest, EpisodesAreDeterministicInTheSeed) {
  const benchmark::Sample s = train_sample(4);
  auto model = std::make_shared<const plan::PlannerModel>(initial_planner_model(small_config(), "x"));
  auto run = [&](std::uint64_t seed) {
    plan::PlannerPolicy policy(model, shipped_detector());
    sim::Env env;
    sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    policy.begin_episode(s.id, seed);
    std::vector<int> actions;
    for (int t = 1; t <= 6; ++t) {
      const sim::Action a = policy.act(o, s.target, t);
      actions.push_back(static_cast<int>(a));
      o = env.step(a).observation;
    }
    return actions;
  };
  EXPECT_EQ(run(1), run(1));
  EXPECT_NE(run(1), run(2));  // near-uniform initial policy: six draws differ
}

}  // namespace
}  // namespace aos::train
