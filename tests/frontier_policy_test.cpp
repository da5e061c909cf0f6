// The frontier-exploration baseline (src/plan/frontier_policy.h): its map agrees with the
// room's true geometry, it maps a room faster than random actions, it seldom
// walks into an obstacle (and learns from a bump), it is deterministic, and with the learned
// detector and stop it finds more targets than random actions on the same episodes; its
// settings file (src/plan/frontier_settings.h) round-trips, refuses bad files in one line
// naming the field, and is refused on the other world.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/evaluation.h"
#include "src/benchmark/sample.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/detect/detector.h"
#include "src/detect/detector_model.h"
#include "tests/shipped_models.h"
#include "src/plan/frontier_policy.h"
#include "src/plan/frontier_settings.h"
#include "src/plan/methods.h"

namespace aos::plan {
namespace {

namespace fs = std::filesystem;

using testing_support::shipped_detector;

benchmark::Sample sample(int split, int index) {
  const benchmark::BenchmarkConfig config;
  return benchmark::make_sample(config, config.splits[static_cast<size_t>(split)], index);
}

int known_cells(const FrontierPolicy& p) {
  int n = 0;
  for (const std::uint8_t c : p.map()) n += c != FrontierPolicy::kUnknown;
  return n;
}

// Steps `policy` (or random actions when null) for `steps` steps from the sample's start;
// returns the map of a frontier policy that watched every frame.
struct Walk {
  int known = 0, occupied = 0, occupied_near_obstacles = 0, refused = 0;
  std::vector<sim::Action> actions;
};
Walk walk(const benchmark::Sample& s, bool frontier, int steps) {
  sim::Env env;
  sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  FrontierPolicy policy(std::make_shared<detect::ObjectDetector>(shipped_detector()));
  policy.begin_episode(s.id, 7);
  Random rng(11);
  Walk w;

  for (int t = 1; t <= steps; ++t) {
    const sim::Action chosen = policy.act(o, s.target, t);  // integrates the frame
    const sim::Action a = frontier ? chosen : static_cast<sim::Action>(rng.index(6));
    const sim::StepResult r = env.step(a);
    w.refused += !r.success;
    if (std::getenv("AOS_DEBUG_FRONTIER")) {
      std::printf("%s t%d %s %s pose %.2f %.2f %.0f %d\n", s.id.c_str(), t, std::string(sim::action_name(a)).c_str(),
                  r.success ? "ok" : "REFUSED", o.pose.x, o.pose.z, o.pose.yaw_deg, o.pose.horizon_deg);
    }
    w.actions.push_back(a);
    o = r.observation;

  }
  const geometry::FreeSpace& truth = sim::EnvGroundTruth::free_space(env);
  for (int cz = 0; cz < 256; ++cz) {
    for (int cx = 0; cx < 256; ++cx) {
      const std::uint8_t c = policy.map()[static_cast<size_t>(cz) * 256 + cx];
      if (c != FrontierPolicy::kOccupied) continue;
      ++w.occupied;
      // Occupied cells are at an obstacle: an agent's disc (0.2 m) there is not free.
      const Eigen::Vector2d centre = policy.cell_centre({cx, cz});
      EXPECT_EQ(policy.cell_of(centre.x(), centre.y()), Eigen::Vector2i(cx, cz));
      w.occupied_near_obstacles += !truth.is_free(centre);
    }
  }
  w.known = known_cells(policy);
  return w;
}

TEST(FrontierPolicyTest, TheMapMatchesTheRoomAndFrontiersMapItFasterThanRandomActions) {
  int frontier_known = 0, random_known = 0;
  for (int index = 0; index < 4; ++index) {
    const benchmark::Sample s = sample(1, index);  // val
    const Walk f = walk(s, true, 25);
    SCOPED_TRACE(s.id);
    ASSERT_GT(f.occupied, 50);
    EXPECT_GE(f.occupied_near_obstacles, 0.97 * f.occupied) << f.occupied_near_obstacles << " of " << f.occupied;
    // The plan never walks into what the map holds as an obstacle; the map does not see
    // everything (low objects below the view), so a few refusals remain possible.
    EXPECT_LE(f.refused, 3);
    // In 10 steps the frontiers have mapped more of the room than random actions (after
    // 25 both have seen most of a room of ~40 m^2, 4,000 cells; measured 1.39x in all).
    frontier_known += walk(s, true, 10).known, random_known += walk(s, false, 10).known;
  }
  EXPECT_GT(frontier_known, 1.2 * random_known) << frontier_known << " against " << random_known;
}

TEST(FrontierPolicyTest, EpisodesAreDeterministic) {
  const benchmark::Sample s = sample(1, 5);
  EXPECT_EQ(walk(s, true, 20).actions, walk(s, true, 20).actions);
}

// With the learned detector and stop (aos_eval --method frontier): more successes at T = 30
// than random actions on the same 40 val episodes.
TEST(FrontierPolicyTest, FindsMoreTargetsThanRandomActions) {
  std::vector<benchmark::Sample> val;
  for (int i = 0; i < 40; ++i) val.push_back(sample(1, i));
  auto successes = [&](const std::string& method) {
    benchmark::EvaluationOptions options;
    apply_method(find_method(method), &options);
    attach_learned_agent(method_files(find_method(method), fs::path(AOS_SOURCE_DIR) / "models"), &options);
    int n = 0;
    for (const benchmark::EpisodeRecord& r : benchmark::run_samples(val, options)) n += benchmark::evaluate(r, 30).success;
    return n;
  };
  const int frontier = successes("frontier"), random = successes("ra");
  EXPECT_GT(frontier, random + 4) << frontier << " against " << random;
}

TEST(FrontierPolicyTest, NeedsTheLearnedDetector) {
  benchmark::EvaluationOptions options;
  options.policy = "frontier";
  options.stop = "gt";
  EXPECT_THROW(benchmark::check_evaluation_options(options), InputError);
}

// The message of the InputError that parsing `text` throws ("" when it parses).
std::string refusal(const std::string& text) {
  try {
    parse_frontier_settings(text, "f.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// `text` with the first `from` replaced by `to` (which must be there).
std::string edited(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(FrontierSettings, RoundTripEveryOption) {
  FrontierSettings s;
  s.world = 2;
  s.chosen_on = "a test";
  s.options.report_confidence = 0.3f, s.options.view_min_m = 1.5, s.options.view_max_m = 2.5;
  s.options.patience_steps = 5, s.options.floor_m = 0.08, s.options.max_expansions = 5000;
  const FrontierSettings back = parse_frontier_settings(frontier_settings_json(s), "f.json");
  EXPECT_EQ(back.world, 2);
  EXPECT_EQ(back.chosen_on, "a test");
  EXPECT_EQ(back.options.report_confidence, 0.3f);  // the same float
  EXPECT_EQ(back.options.view_min_m, 1.5);
  EXPECT_EQ(back.options.view_max_m, 2.5);
  EXPECT_EQ(back.options.patience_steps, 5);
  EXPECT_EQ(back.options.floor_m, 0.08);
  EXPECT_EQ(back.options.max_expansions, 5000);
  EXPECT_EQ(back.options.cell_m, FrontierOptions{}.cell_m);
  EXPECT_EQ(frontier_settings_json(back), frontier_settings_json(s));
}

TEST(FrontierSettings, BadFilesAreRefusedNamingTheField) {
  const std::string good = frontier_settings_json(FrontierSettings{});
  EXPECT_EQ(refusal(good), "");
  EXPECT_EQ(refusal(good.substr(0, good.size() / 2)), "f.json: not valid JSON (truncated or corrupt model file?)");
  EXPECT_EQ(refusal(edited(good, "aos-frontier", "aos-track")),
            "f.json: not a frontier settings file (field 'format' is not \"aos-frontier\")");
  // A value changed by hand no longer matches the checksum.
  EXPECT_NE(refusal(edited(good, "\"patience_steps\": 3", "\"patience_steps\": 4")).find("field 'checksum'"),
            std::string::npos);
  // The same edits with the checksum dropped (a file written before checksums is read as it is):
  const std::string plain = good.substr(0, good.find(",\n \"checksum\"")) + "\n}\n";
  EXPECT_EQ(refusal(plain), "");
  EXPECT_EQ(refusal(edited(plain, "\"patience_steps\": 3", "\"patience_steps\": 0")),
            "f.json: field 'options.patience_steps': must be in 1..100, got 0");
  EXPECT_EQ(refusal(edited(plain, "\"view_min_m\": 1.0", "\"view_min_m\": 3.0")),
            "f.json: field 'options.view_max_m': must be at least view_min_m (3)");
  EXPECT_EQ(refusal(edited(plain, "\"cell_m\"", "\"cell_size\"")), "f.json: field 'options.cell_size': unknown option");
  EXPECT_EQ(refusal(edited(plain, "\"report_confidence\"", "\"report\"")), "f.json: field 'options.report': unknown option");
  EXPECT_EQ(refusal(edited(plain, "\"map_cells\": 256", "\"map_cells\": 25.6")),
            "f.json: field 'options.map_cells': expected an integer");
  EXPECT_EQ(refusal(edited(plain, "\"world\": 1", "\"world\": 3")), "f.json: field 'world': must be 1 or 2, got 3");
}

// The shipped files were written by scripts/frontier_settings.py: the C++ reader accepts
// their checksums, and world 1's are FrontierOptions' defaults (the settings chosen there).
TEST(FrontierSettings, TheShippedFilesVerify) {
  const FrontierSettings w1 = read_frontier_settings(fs::path(AOS_SOURCE_DIR) / "models/frontier.json");
  EXPECT_EQ(w1.world, 1);
  EXPECT_EQ(frontier_settings_json(FrontierSettings{FrontierOptions{}, 1, w1.chosen_on}), frontier_settings_json(w1));
  const fs::path w2 = fs::path(AOS_SOURCE_DIR) / "models/world2/frontier.json";
  if (fs::exists(w2)) {
    EXPECT_EQ(read_frontier_settings(w2).world, 2);
  }
}

TEST(FrontierSettings, SettingsOfTheOtherWorldAreRefused) {
  const fs::path path = fs::temp_directory_path() / "aos_frontier_world2_test.json";
  FrontierSettings s;
  s.world = 2;
  write_file_atomically(path, frontier_settings_json(s));
  benchmark::EvaluationOptions options;
  apply_method(find_method("frontier"), &options);
  AgentFiles files = method_files(find_method("frontier"), fs::path(AOS_SOURCE_DIR) / "models");
  files.planner_model = path;
  files.world = 1, files.benchmark = "B";
  try {
    attach_learned_agent(files, &options);
    ADD_FAILURE() << "world-2 settings were accepted on world 1";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frontier settings chosen on world 2, but B is world 1"), std::string::npos)
        << e.what();
  }
  fs::remove(path);
}

}  // namespace
}  // namespace aos::plan
