// TD-RL (docs/baselines.md, "TD-RL"): the target images (built from train rooms, the
// features of what the detector sees there, stored in the model), the per-episode choice,
// the model file with them, the config's rules, and a short training through both stages'
// code with the policy that runs the result. The siamese network's gradient check is in
// planner_network_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/runner.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"
#include "src/plan/target_images.h"
#include "src/sim/env.h"
#include "tests/planner_test_support.h"
#include "tests/shipped_models.h"
#include "train/planner_config.h"
#include "train/planner_training.h"
#include "train/search_environment.h"

namespace aos::train {
namespace {

namespace fs = std::filesystem;
using testing_support::shipped_detector;

PlannerConfig td_rl_config() {
  PlannerConfig c;
  c.network.visual = 16, c.network.word = 16, c.network.hidden = 12, c.network.time = 4;
  c.encoder = plan::kTargetFreeEncoderVersion;
  c.target_images_per_category = 2;
  return c;
}

const std::vector<benchmark::Sample>& train_samples() { return testing_support::every_category_train_samples(); }

using testing_support::scratch;
using testing_support::expect_input_error;

TEST(TdRlTest, TargetImagesAreTheOraclesFinalViewsInDistinctTrainRooms) {
  const PlannerConfig config = td_rl_config();
  const plan::PlannerModel m = initial_planner_model(config, "h", train_samples(), shipped_detector());
  ASSERT_TRUE(m.shape.target_images);
  ASSERT_EQ(m.shape.targets, 12);
  ASSERT_EQ(m.target_images.size(), 12u);
  const plan::PlannerNetwork<float> layout(m.shape, 1, 1);
  for (int c = 0; c < 6; ++c) {
    const plan::TargetImage& a = m.target_images[static_cast<size_t>(2 * c)];
    const plan::TargetImage& b = m.target_images[static_cast<size_t>(2 * c + 1)];
    EXPECT_EQ(a.category, sim::target_categories()[static_cast<size_t>(c)]);
    EXPECT_EQ(b.category, a.category);
    EXPECT_NE(a.room, b.room);
  }
  // Column 5 is its sample's oracle final view, encoded by the target-free encoder.
  const plan::TargetImage& image = m.target_images[5];
  const benchmark::Sample* s = nullptr;
  for (const auto& t : train_samples()) {
    if (t.id == image.sample) s = &t;
  }
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->room, image.room);
  sim::Env env;
  sim::Observation o = env.reset(sim::SceneSpec{s->room, s->seed, s->target}, s->start);
  for (const sim::Action a : s->oracle_actions) o = env.step(a).observation;
  detect::ObjectDetector detector(shipped_detector());
  detector.analyse(o);
  plan::AgentMemory memory;
  memory.begin(o.pose);
  plan::EncodedObservation features;
  plan::encode_observation(o, detector, std::nullopt, s->target, memory, 3, features);
  const float* column = m.parameters.data() + layout.word_embedding.offset + 5 * m.shape.features;
  for (int i = 0; i < m.shape.features; ++i) ASSERT_EQ(column[i], features[i]) << "feature " << i;
  // The category's own evidence is in view (the oracle's final view detects the target).
  const int cls = detect::class_index(s->target);
  EXPECT_GT(features.segment<16>(16 * cls).maxCoeff(), 0.5f);
  // Deterministic.
  const plan::PlannerModel again = initial_planner_model(config, "h", train_samples(), shipped_detector());
  EXPECT_EQ(again.parameters, m.parameters);
  EXPECT_EQ(again.target_images, m.target_images);
  // Too few rooms for the count asked.
  PlannerConfig many = config;
  many.target_images_per_category = 40;
  EXPECT_NE(expect_input_error([&] { initial_planner_model(many, "h", train_samples(), shipped_detector()); })
                .find("rooms with a Box, network.target_images_per_category is 40"),
            std::string::npos);
}

TEST(TdRlTest, AnEpisodeIsShownAnImageOfItsCategoryFromAnotherRoom) {
  const std::vector<plan::TargetImage> images = {{sim::Category::kBox, 1, "a"},
                                                 {sim::Category::kBox, 2, "b"},
                                                 {sim::Category::kStatue, 2, "c"},
                                                 {sim::Category::kBox, 3, "d"}};
  std::set<int> seen;
  for (std::uint64_t key = 0; key < 64; ++key) {
    const int i = plan::pick_target_image(images, sim::Category::kBox, key, 2);
    EXPECT_TRUE(i == 0 || i == 3) << i;
    EXPECT_EQ(i, plan::pick_target_image(images, sim::Category::kBox, key, 2));
    seen.insert(i);
  }
  EXPECT_EQ(seen.size(), 2u);  // both rooms are used
  // Only the episode's own room has one: it is shown (better than nothing).
  EXPECT_EQ(plan::pick_target_image(images, sim::Category::kStatue, 9, 2), 2);
  EXPECT_EQ(expect_input_error([&] { plan::pick_target_image(images, sim::Category::kHousePlant, 0); }),
            "target images: none of category HousePlant");
}

TEST(TdRlTest, TheModelFileKeepsTheImagesAndRejectsInconsistentOnes) {
  const plan::PlannerModel m = initial_planner_model(td_rl_config(), "h", train_samples(), shipped_detector());
  const fs::path path = scratch("td.bin");
  plan::save_planner_model(path, m);
  const plan::PlannerModel back = plan::load_planner_model(path);
  EXPECT_TRUE(back.shape == m.shape);
  EXPECT_EQ(back.target_images, m.target_images);
  EXPECT_EQ(back.parameters, m.parameters);
  const std::string p = path.string();
  plan::FloatArrayFile f;
  f.arrays.emplace_back("parameters", m.parameters);
  auto load_with = [&](const nlohmann::json& header) {
    f.header = header;
    plan::write_float_array_file(path, "AOSPLNR1", f);
    return expect_input_error([&] { plan::load_planner_model(path); });
  };
  nlohmann::json h = m.header();
  h["target_images"].erase(0);
  EXPECT_EQ(load_with(h), p + ": field 'target_images': 11 entries, network.targets is 12");
  h = m.header();
  for (auto& t : h["target_images"]) {
    if (t["category"] == "Statue") t["category"] = "Box";
  }
  EXPECT_EQ(load_with(h), p + ": field 'target_images': none of category Statue");
  h = m.header();
  h["target_images"][3]["category"] = "Sofa";
  EXPECT_EQ(load_with(h), p + ": field 'target_images': unknown category 'Sofa'");
  h = m.header();
  h["encoder_version"] = 1, h["network"]["features"] = 72;
  EXPECT_EQ(load_with(h), p + ": field 'encoder_version': target images need the target-free encoder version 3 or an "
                              "image encoder (5, 6), got 1");
  h = m.header();
  h.erase("target_images");
  EXPECT_EQ(load_with(h), p + ": field 'target_images': missing or not a list");
}

TEST(TdRlTest, TheConfigNeedsTheTargetFreeEncoder) {
  const std::string yaml = "encoder: 1\nnetwork: {target_images_per_category: 4}\n";
  EXPECT_EQ(expect_input_error([&] { parse_planner_config(yaml, "td.yaml"); }),
            "td.yaml: key 'encoder': must be 3 (the target-free features) or an image encoder (5, 6) with "
            "network.target_images_per_category, got 1");
  const PlannerConfig c = parse_planner_config("encoder: 3\nnetwork: {target_images_per_category: 4}\n", "td.yaml");
  EXPECT_TRUE(c.shape().target_images);
  EXPECT_EQ(c.shape().targets, 24);
  EXPECT_EQ(c.shape().word, c.shape().visual);
  EXPECT_NE(c.canonical().find("target_images_per_category=4"), std::string::npos);
  // The other planners' canonical form (and so their models' config hashes) is unchanged.
  EXPECT_EQ(PlannerConfig{}.canonical().find("target_images"), std::string::npos);
}

// The image TD-RL (configs/baselines/td_rl.yaml): the table holds the oracle's final views
// as 64 x 64 images, which go through the observation's CNN (shared weights).
TEST(TdRlTest, TheImageVariantStoresTheRenderedViewsAndSharesTheCnn) {
  PlannerConfig config = td_rl_config();
  config.encoder = plan::kRgbImageEncoderVersion;
  const plan::PlannerModel m = initial_planner_model(config, "h", train_samples(), shipped_detector());
  ASSERT_EQ(m.shape.image_channels, 3);
  ASSERT_EQ(m.shape.features, 3 * 64 * 64);
  const plan::PlannerNetwork<float> layout(m.shape, 1, 1);
  ASSERT_NE(layout.target_cnn, nullptr);
  EXPECT_EQ(layout.target_cnn->conv[0].offset, layout.cnn->conv[0].offset);
  const plan::TargetImage& image = m.target_images[5];
  const benchmark::Sample* s = nullptr;
  for (const auto& t : train_samples()) {
    if (t.id == image.sample) s = &t;
  }
  ASSERT_NE(s, nullptr);
  sim::Env env;
  sim::Observation o = env.reset(sim::SceneSpec{s->room, s->seed, s->target}, s->start);
  for (const sim::Action a : s->oracle_actions) o = env.step(a).observation;
  std::vector<float> expected(static_cast<size_t>(m.shape.features));
  plan::encode_image(o, 3, expected.data());
  const float* column = m.parameters.data() + layout.word_embedding.offset + 5 * m.shape.features;
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), column));
  const fs::path path = scratch("td_cnn.bin");
  plan::save_planner_model(path, m);
  EXPECT_TRUE(plan::load_planner_model(path).shape == m.shape);
}

// Both stages' code trains a TD-RL model (a few updates), each environment shown an image
// of its target from another room; the policy then runs it, deterministically in the seed.
TEST(TdRlTest, TrainsAndRunsAsAPlannerWithItsTargetImages) {
  PlannerConfig config = td_rl_config();
  config.a2c.envs = 4, config.a2c.chunks = 2, config.a2c.rollout = 4, config.a2c.env_steps = 32;
  config.a2c.val_episodes = 0, config.a2c.checkpoint_every = 1000;
  PlannerTrainingOptions options;
  options.out = scratch("td_a2c.bin");
  options.detector_model_hash = "h";
  const plan::PlannerModel trained =
      train_planner_a2c(config, shipped_detector(), train_samples(), {}, nullptr, options);
  EXPECT_EQ(trained.env_steps, 32);
  EXPECT_EQ(trained.target_images.size(), 12u);
  // The image table is an input: training left it as built.
  const plan::PlannerModel init = initial_planner_model(config, "h", train_samples(), shipped_detector());
  const plan::PlannerNetwork<float> layout(trained.shape, 1, 1);
  const auto table = [&](const plan::PlannerModel& m) {
    const auto begin = m.parameters.begin() + layout.word_embedding.offset;
    return std::vector<float>(begin, begin + layout.word_embedding.parameter_count());
  };
  EXPECT_EQ(table(trained), table(init));
  EXPECT_NE(trained.parameters, init.parameters);

  SearchEnvironment env(shipped_detector(), config.reward, false, config.encoder);
  env.set_target_images(std::make_shared<const std::vector<plan::TargetImage>>(trained.target_images));
  const benchmark::Sample& s = train_samples()[4];
  env.reset(EpisodeStart{sim::SceneSpec{s.room, s.seed, s.target}, s.start});
  const plan::TargetImage& shown = trained.target_images[static_cast<size_t>(env.target_input())];
  EXPECT_EQ(shown.category, s.target);
  EXPECT_NE(shown.room, s.room);

  auto model = std::make_shared<const plan::PlannerModel>(trained);
  auto run = [&](std::uint64_t seed) {
    plan::PlannerPolicy policy(model, shipped_detector());
    sim::Env world;
    sim::Observation o = world.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    policy.begin_episode(s.id, seed);
    std::vector<int> actions;
    for (int t = 1; t <= 6; ++t) {
      const sim::Action a = policy.act(o, s.target, t);
      actions.push_back(static_cast<int>(a));
      o = world.step(a).observation;
    }
    return actions;
  };
  EXPECT_EQ(run(3), run(3));
}

}  // namespace
}  // namespace aos::train
