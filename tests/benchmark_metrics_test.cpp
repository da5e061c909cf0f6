// Metrics on hand-written episodes with known R@T, MIoU@T, MEL@T and SPL; episode log
// round trips and errors; the runner on a real scene with the oracle diagnostics.
#include <map>

#include <gtest/gtest.h>

#include "geometry/box_iou.h"
#include "src/benchmark/episode_log.h"
#include "src/benchmark/runner.h"
#include "src/sim/target_view.h"
#include "src/common/error.h"

namespace aos::benchmark {
namespace {

const geometry::OrientedBox kTruth = geometry::box_from_yaw({1, 0.5, 2}, {0.4, 0.4, 0.4}, 0.3);

// A record of n steps whose IoU is `iou_at[t]` (prediction present when iou > 0).
EpisodeRecord record(const std::string& id, int n, std::map<int, double> iou_at, std::optional<int> stop,
                     int oracle, const std::string& difficulty = "easy") {
  EpisodeRecord r;
  r.sample_id = id;
  r.difficulty = difficulty;
  r.oracle_length = oracle;
  r.target_box = kTruth;
  r.stop_step = stop;
  for (int t = 1; t <= n; ++t) {
    StepRecord s;
    s.t = t;
    if (iou_at.count(t)) {
      s.prediction = kTruth;
      s.iou = iou_at[t];
    }
    if (t < n) s.action = "MoveAhead";
    r.steps.push_back(s);
  }
  return r;
}

std::vector<EpisodeRecord> four_episodes() {
  return {
      record("A", 3, {{3, 0.8}}, 3, 2),                  // stops at 3: success, 2 actions = oracle
      record("B", 30, {{10, 0.3}}, std::nullopt, 5),     // never stops; IoU 0.3 only at step 10
      record("C", 1, {{1, 0.1}}, 1, 4, "hard"),          // stops at once with a poor box: failure
      record("D", 15, {{15, 0.5}}, 15, 12, "hard"),      // stops at 15
  };
}

TEST(Metrics, StopErrorRateCountsWrongStopsAndMissedStops) {
  const auto e = four_episodes();
  // T = 10: B never stops although step 10 had IoU 0.3; C stops with IoU 0.1; A stops
  // right; D stops only at 15 and saw no good box by 10.
  EXPECT_FALSE(stop_error(e[0], 10));
  EXPECT_TRUE(stop_error(e[1], 10));
  EXPECT_TRUE(stop_error(e[2], 10));
  EXPECT_FALSE(stop_error(e[3], 10));
  EXPECT_DOUBLE_EQ(compute_metrics(e, 10).stop_error_rate.value, 50.0);
  // T = 5: B's good box comes later, so only C is wrong.
  EXPECT_FALSE(stop_error(e[1], 5));
  EXPECT_DOUBLE_EQ(compute_metrics(e, 5).stop_error_rate.value, 25.0);
  // T = 30: D's stop at 15 with IoU 0.5 is right.
  EXPECT_FALSE(stop_error(e[3], 30));
  EXPECT_DOUBLE_EQ(compute_metrics(e, 30).stop_error_rate.value, 50.0);
  EXPECT_DOUBLE_EQ(compute_metrics(e, 30, "hard").stop_error_rate.value, 50.0);
}

TEST(Metrics, KnownValuesAtT10) {
  const Metrics m = compute_metrics(four_episodes(), 10);
  EXPECT_EQ(m.episodes, 4);
  EXPECT_DOUBLE_EQ(m.recall.value, 50.0);
  EXPECT_DOUBLE_EQ(m.miou.value, 27.5);                   // (0.8 + 0.3 + 0 + 0) / 4
  EXPECT_DOUBLE_EQ(m.mel.value, 8.25);                    // (3 + 10 + 10 + 10) / 4
  EXPECT_DOUBLE_EQ(m.spl.value, 37.5);                    // (1 + 5/10 + 0 + 0) / 4
  EXPECT_LE(m.recall.ci_low, m.recall.value);
  EXPECT_GE(m.recall.ci_high, m.recall.value);
  EXPECT_LT(m.recall.ci_low, m.recall.ci_high);
}

TEST(Metrics, KnownValuesAtT20AndPerDifficulty) {
  const Metrics m = compute_metrics(four_episodes(), 20);
  EXPECT_DOUBLE_EQ(m.recall.value, 50.0);                 // A and D
  EXPECT_DOUBLE_EQ(m.miou.value, 32.5);                   // (0.8 + 0.5) / 4
  EXPECT_DOUBLE_EQ(m.mel.value, 14.5);                    // (3 + 20 + 20 + 15) / 4
  EXPECT_NEAR(m.spl.value, 100.0 * (1.0 + 12.0 / 14.0) / 4, 1e-12);
  const Metrics hard = compute_metrics(four_episodes(), 20, "hard");
  EXPECT_EQ(hard.episodes, 2);
  EXPECT_DOUBLE_EQ(hard.recall.value, 50.0);
  EXPECT_DOUBLE_EQ(hard.mel.value, 17.5);                 // (20 + 15) / 2
  const Metrics none = compute_metrics(four_episodes(), 20, "moderate");
  EXPECT_EQ(none.episodes, 0);
}

TEST(Metrics, PerTargetCategory) {
  std::vector<EpisodeRecord> e = four_episodes();
  e[0].target = "Statue";  // A: success at T = 20
  e[1].target = "Box";     // B: failure
  e[2].target = "Statue";  // C: failure
  e[3].target = "Box";     // D: success
  const Metrics statue = compute_metrics(e, 20, "Statue");
  EXPECT_EQ(statue.episodes, 2);
  EXPECT_DOUBLE_EQ(statue.recall.value, 50.0);
  EXPECT_DOUBLE_EQ(statue.mel.value, 11.5);  // (3 + 20) / 2
  const Metrics box = compute_metrics(e, 20, "Box");
  EXPECT_EQ(box.episodes, 2);
  EXPECT_DOUBLE_EQ(box.mel.value, 17.5);  // (20 + 15) / 2
  EXPECT_EQ(compute_metrics(e, 20, "HousePlant").episodes, 0);
  // The table has category rows only when asked, and only for categories with episodes.
  const std::string plain = metrics_table(e, {20});
  const std::string by_category = metrics_table(e, {20}, true);
  EXPECT_EQ(plain.find("| Statue |"), std::string::npos) << plain;
  EXPECT_NE(by_category.find("| 20 | Statue | 2 | 50.00 |"), std::string::npos) << by_category;
  EXPECT_NE(by_category.find("| 20 | Box | 2 | 50.00 |"), std::string::npos) << by_category;
  EXPECT_EQ(by_category.find("HousePlant"), std::string::npos) << by_category;
  EXPECT_EQ(report_subsets().size(), 10u);
  EXPECT_EQ(report_subsets()[4], "Box");
}

TEST(Metrics, ThresholdIsStrict) {
  // IoU exactly 0.25 is not a success (the paper: IoU > 0.25).
  const EpisodeOutcome o = evaluate(record("E", 2, {{2, 0.25}}, 2, 1), 10);
  EXPECT_FALSE(o.success);
  EXPECT_EQ(o.length, 10);
  EXPECT_TRUE(evaluate(record("F", 2, {{2, 0.2500001}}, 2, 1), 10).success);
}

TEST(Metrics, BootstrapIsDeterministicAndDegenerateWhenConstant) {
  const auto a = compute_metrics(four_episodes(), 10), b = compute_metrics(four_episodes(), 10);
  EXPECT_EQ(a.recall.ci_low, b.recall.ci_low);
  EXPECT_EQ(a.miou.ci_high, b.miou.ci_high);
  std::vector<EpisodeRecord> same(20, record("S", 3, {{3, 0.9}}, 3, 2));
  const Metrics m = compute_metrics(same, 10);
  EXPECT_DOUBLE_EQ(m.recall.ci_low, 100.0);
  EXPECT_DOUBLE_EQ(m.recall.ci_high, 100.0);
}

TEST(EpisodeLog, RoundTripAndExactRescore) {
  std::vector<EpisodeRecord> records = four_episodes();
  records[2].target = "WateringCan";
  std::string text;
  for (const auto& r : records) text += episode_json_line(r) + "\n";
  std::vector<EpisodeRecord> back = parse_episode_log(text, "log.jsonl");
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(back[2].target, "WateringCan");
  EXPECT_EQ(back[0].target, "");  // none recorded: none written, none read (as in older logs)
  EXPECT_EQ(text.find("\"target\":\"\""), std::string::npos) << text;
  EXPECT_EQ(back[1].steps.size(), 30u);
  EXPECT_EQ(back[1].steps[0].action, "MoveAhead");
  EXPECT_EQ(back[1].steps[29].action, "");
  EXPECT_EQ(back[0].stop_step, 3);
  EXPECT_FALSE(back[1].stop_step.has_value());
  EXPECT_DOUBLE_EQ(compute_metrics(back, 10).miou.value, 27.5);
  // The logged IoUs were made up; the exact re-score sets them to IoU(truth, truth) = 1.
  EXPECT_EQ(rescore_exact(back), 4);
  EXPECT_DOUBLE_EQ(compute_metrics(back, 20).recall.value, 75.0);  // C now succeeds too
}

TEST(EpisodeLog, RefusedMovesAndLooksRoundTripAndOldLogsStillRead) {
  EpisodeRecord r = record("R", 3, {}, std::nullopt, 2);
  r.steps[0].collided = true;  // the move after step 1 was refused
  r.steps[1].failed = true;    // the look after step 2 was refused
  const std::string line = episode_json_line(r);
  EXPECT_NE(line.find("\"collided\":true"), std::string::npos) << line;
  EXPECT_NE(line.find("\"failed\":true"), std::string::npos) << line;
  const auto back = parse_episode_log(line + "\n", "log.jsonl");
  ASSERT_EQ(back[0].steps.size(), 3u);
  EXPECT_TRUE(back[0].steps[0].collided);
  EXPECT_FALSE(back[0].steps[0].failed);
  EXPECT_TRUE(back[0].steps[1].failed);
  EXPECT_FALSE(back[0].steps[2].collided);  // the last step takes no action: no flags
  // A log without the flags (written before they existed) reads as all false.
  std::string old = line;
  for (const std::string key : {",\"collided\":true", ",\"collided\":false", ",\"failed\":true", ",\"failed\":false"}) {
    for (size_t at; (at = old.find(key)) != std::string::npos;) old.erase(at, key.size());
  }
  ASSERT_EQ(old.find("collided"), std::string::npos) << old;
  const auto plain = parse_episode_log(old + "\n", "log.jsonl");
  EXPECT_FALSE(plain[0].steps[0].collided);
  EXPECT_FALSE(plain[0].steps[1].failed);
}

TEST(EpisodeLog, ErrorsNameFileAndLine) {
  auto error_of = [](const std::string& text) {
    try {
      parse_episode_log(text, "log.jsonl");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(error_of("\n{not json\n"), "log.jsonl:2: not valid JSON");
  EXPECT_EQ(error_of("{\"sample_id\": \"x\"}\n").rfind("log.jsonl:1: ", 0), 0u);
  std::string line = episode_json_line(record("A", 3, {{3, 0.8}}, 3, 2));
  line.replace(line.find("\"stop_step\":3"), 13, "\"stop_step\":9");
  EXPECT_EQ(error_of(line), "log.jsonl:1: stop_step 9 is outside 1..3");
}

// Looks down on every step: from horizon 60 on, each look is refused.
class LookDownPolicy final : public Policy {
 public:
  std::string name() const override { return "look-down"; }
  void begin_episode(const std::string&, std::uint64_t) override {}
  sim::Action act(const sim::Observation&, sim::Category, int) override { return sim::Action::kLookDown; }
};

TEST(Runner, RecordsRefusedLooks) {
  sim::Env env;
  EpisodeSpec spec;
  spec.id = "look";
  spec.scene = sim::SceneSpec{4, 2, sim::Category::kHousePlant};
  env.reset(spec.scene);
  spec.start = env.pose();
  spec.start.horizon_deg = 0;
  LookDownPolicy policy;
  auto detector = make_gt_detector(env);
  // A stop that never fires, so that all five steps run.
  class Never final : public StopController {
   public:
    std::string name() const override { return "never"; }
    double confidence(const sim::Observation&, const std::optional<geometry::OrientedBox>&) override { return 0.0; }
  } never;
  const EpisodeRecord r = run_episode(env, spec, *detector, never, policy, RunnerOptions{5});
  ASSERT_EQ(r.steps.size(), 5u);
  // Horizon 0 -> 30 -> 60, then refused twice; the last step takes no action.
  EXPECT_FALSE(r.steps[0].failed);
  EXPECT_FALSE(r.steps[1].failed);
  EXPECT_TRUE(r.steps[2].failed);
  EXPECT_TRUE(r.steps[3].failed);
  EXPECT_FALSE(r.steps[4].failed);
  for (const auto& s : r.steps) EXPECT_FALSE(s.collided);
}

TEST(Runner, GtDetectorAndGtStopStopAtTheFirstGoodView) {
  sim::Env env;
  sim::Env probe;
  probe.reset(sim::SceneSpec{4, 2, sim::Category::kHousePlant});
  const sim::Scene& scene = sim::EnvGroundTruth::scene(probe);
  const auto best = sim::TargetViews(scene, geometry::PinholeCamera{}).best_view(sim::EnvGroundTruth::free_space(probe));
  ASSERT_TRUE(best.has_value());
  EpisodeSpec spec{"s1", scene.spec, best->pose, "easy", 0, 1};
  auto detector = make_gt_detector(env);
  auto stop = make_gt_stop(env);
  auto policy = make_random_policy();
  const EpisodeRecord r = run_episode(env, spec, *detector, *stop, *policy);
  EXPECT_EQ(r.target, "HousePlant");
  ASSERT_EQ(r.steps.size(), 1u);  // the target is in good view at the start
  EXPECT_EQ(r.stop_step, 1);
  EXPECT_DOUBLE_EQ(r.steps[0].iou, 1.0);
  EXPECT_TRUE(evaluate(r, 10).success);
}

TEST(Runner, RandomPolicyIsSeededAndRunsToTheBudget) {
  sim::Env env;
  auto detector = make_gt_detector(env, 2.0);  // never "sees" anything: fraction <= 1
  auto stop = make_gt_stop(env);
  auto policy = make_random_policy();
  EpisodeSpec spec{"s2", sim::SceneSpec{9, 3, sim::Category::kBox}, {}, "hard", 10, 77};
  sim::Env probe;
  spec.start = probe.reset(spec.scene).pose;
  const EpisodeRecord a = run_episode(env, spec, *detector, *stop, *policy);
  const EpisodeRecord b = run_episode(env, spec, *detector, *stop, *policy);
  ASSERT_EQ(a.steps.size(), 30u);
  EXPECT_FALSE(a.stop_step.has_value());
  for (size_t i = 0; i < a.steps.size(); ++i) EXPECT_EQ(a.steps[i].action, b.steps[i].action);
  EXPECT_FALSE(evaluate(a, 30).success);
  EXPECT_EQ(evaluate(a, 30).length, 30);
}

}  // namespace
}  // namespace aos::benchmark
