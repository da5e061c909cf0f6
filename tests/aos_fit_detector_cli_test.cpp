// aos_fit_detector and aos_eval with the learned detector: a tiny benchmark fitted and
// evaluated end to end, and every bad model, config and flag case as one line and exit 2.
#include <nlohmann/json.hpp>

#include "tests/cli_test_support.h"

namespace aos::testing_support {
namespace {

class FitDetectorCli : public CliTest {
 protected:
  FitDetectorCli() : CliTest(AOS_FIT_DETECTOR_BINARY) {}
  Outcome eval(const std::string& args) { return run_captured(std::string(AOS_EVAL_BINARY) + " " + args, dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

TEST_F(FitDetectorCli, BadConfigModelAndFlagsExitTwoWithOneLine) {
  write("bad.yaml", "classifier: {hiden: 3}\n");
  write("samples.jsonl", "");
  Outcome o = run("--benchmark " + dir.string() + " --config " + path("bad.yaml"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: " + path("bad.yaml") + ": key 'classifier.hiden': unknown key\n");
  o = run("--benchmark " + dir.string() + " --evaluate --model " + path("missing.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: " + path("missing.json") + ": cannot open for reading\n");
  write("truncated.json", "{\"format\": \"aos-detector\", \"format_version\": 1, \"feature_ver");
  o = run("--benchmark " + dir.string() + " --evaluate --model " + path("truncated.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: " + path("truncated.json") + ": not valid JSON (truncated or corrupt model file?)\n");
  // aos_eval loads the same model files with the same messages.
  o = eval("--benchmark " + dir.string() + " --detector learned --stop learned --detector-model " + path("truncated.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("truncated.json") + ": not valid JSON (truncated or corrupt model file?)\n");
  write("v2.json", "{\"format\": \"aos-detector\", \"format_version\": 2}");
  o = eval("--benchmark " + dir.string() + " --detector learned --detector-model " + path("v2.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("v2.json") + ": field 'format_version': this build reads version 1, got 2\n");
  o = run("--benchmark " + dir.string() + " --views range");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: --views needs --evaluate\n");
  o = run("--benchmark " + dir.string() + " --evaluate --views range --plot " + path("p.png"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: --plot draws the calibration of --views oracle; plot a range report with "
                   "python3 scripts/plot_detector_range.py REPORT.json OUT.png\n");
  o = run("--benchmark " + dir.string() + " --evaluate --views far");
  EXPECT_EQ(o.code, 2);
  o = eval("--benchmark " + dir.string() + " --detector gt --stop learned");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop learned needs --detector learned: the controller scores the learned detector's own "
                   "detections\n");
}

TEST_F(FitDetectorCli, TinyBenchmarkFitsEvaluatesAndRunsTheLearnedRows) {
  // Train rooms 1-2 so that 12 samples cover the six categories (they change every
  // `rooms` indices).
  write("bench.yaml",
        "splits:\n  train: {rooms: [1, 2], samples: 12, fixed_start: false, max_oracle_length: 60}\n"
        "  val: {rooms: [21, 25], samples: 4}\n  test: {rooms: [26, 30], samples: 4}\n");
  Outcome o = run_captured(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + path("bench.yaml") + " --out " +
                               path("bench"),
                           dir);
  ASSERT_EQ(o.code, 0) << o.err;
  write("det.yaml",
        "views: {oracle_path: 3, viewpoint: 2, random_walk: 1, random_walk_steps: 4, random_free: 1}\n"
        "classifier: {hidden: 16, max_iterations: 40}\nbox_head: {max_iterations: 10}\n"
        "controller: {hidden: 8, max_iterations: 40}\n");
  o = run("--benchmark " + path("bench") + " --config " + path("det.yaml") + " --out " + path("det.json") +
          " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("classifier (softmax cross-entropy, L-BFGS):"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("controller (smooth-L1 on IoU, L-BFGS):"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("wrote " + path("det.json")), std::string::npos);
  const auto model = nlohmann::json::parse(slurp(dir / "det.json"));
  EXPECT_EQ(model["format"], "aos-detector");
  EXPECT_EQ(model["metadata"]["train_samples"], 12);
  EXPECT_TRUE(model["metadata"].contains("val_oracle_views"));
  // --evaluate writes the report and the calibration plot.
  o = run("--benchmark " + path("bench") + " --evaluate --model " + path("det.json") + " --split val --report " +
          path("eval.json") + " --plot " + path("calibration.png"));
  ASSERT_EQ(o.code, 0) << o.err;
  const auto report = nlohmann::json::parse(slurp(dir / "eval.json"));
  EXPECT_EQ(report["subsets"]["all"]["views"], 4);
  EXPECT_EQ(report["confusion"].size(), 7u);
  EXPECT_GT(fs::file_size(dir / "calibration.png"), 1000u);
  // --views range: the range report over the same samples.
  o = run("--benchmark " + path("bench") + " --evaluate --views range --model " + path("det.json") +
          " --split val --threads 2 --report " + path("range.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("Where views fail, 2-3 m"), std::string::npos) << o.out;
  const auto range = nlohmann::json::parse(slurp(dir / "range.json"));
  EXPECT_EQ(range["samples"], 4);
  EXPECT_EQ(range["categories"]["all"]["half"].size(), 6u);
  int views = 0;
  for (const char* visible : {"none", "partly", "half"}) {
    for (const auto& cell : range["categories"]["all"][visible]) views += cell["views"].get<int>();
  }
  EXPECT_EQ(views, range["views"].get<int>());
  // The paper's rows with the learned detector and stop: ND and RA.
  for (const std::string policy : {"none", "random"}) {
    o = eval("--benchmark " + path("bench") + " --split test --policy " + policy +
             " --detector learned --stop learned --detector-model " + path("det.json") + " --out " + path("r.json"));
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_NE(o.out.find("(learned agent: no ground truth)"), std::string::npos) << o.out;
    const auto r = nlohmann::json::parse(slurp(dir / "r.json"));
    EXPECT_EQ(r["oracle_diagnostic"], false);
    EXPECT_EQ(r["episodes"], 4);
    EXPECT_TRUE(r["metrics"]["30"]["all"].contains("stop_error_rate"));
    if (policy == "none") {
      EXPECT_LE(r["metrics"]["30"]["all"]["MEL"].get<double>(), 30.0);
    }
  }
  // The tracked stop: random searches of the train split, a track fit on them (the same
  // bytes on 1 and 2 threads), and the RA row with the tracked stop.
  o = eval("--benchmark " + path("bench") + " --split train --policy random --detector learned --stop learned "
           "--detector-model " + path("det.json") + " --searches " + path("searches.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "searches.jsonl").rfind("{\"sample_id\":\"train-00000\",\"target\":", 0), 0u);
  o = eval("--benchmark " + path("bench") + " --split val --policy random --detector learned --stop learned "
           "--detector-model " + path("det.json") + " --searches " + path("val_searches.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  write("track.yaml",
        "searches: searches.jsonl\nval_searches: val_searches.jsonl\nthresholds: [0.3, 0.2, 0.6]\n"
        "controller: {hidden: 4, max_iterations: 30}\n");
  for (const std::string threads : {"1", "2"}) {
    o = run("--track --benchmark " + path("bench") + " --model " + path("det.json") + " --config " + path("track.yaml") +
            " --out " + path("track" + threads + ".json") + " --threads " + threads);
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_NE(o.out.find("track controller (smooth-L1 on IoU, L-BFGS):"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("<- chosen"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("(chosen on val)"), std::string::npos) << o.out;
  }
  EXPECT_EQ(slurp(dir / "track1.json"), slurp(dir / "track2.json"));
  const auto track = nlohmann::json::parse(slurp(dir / "track1.json"));
  EXPECT_EQ(track["format"], "aos-track");
  EXPECT_EQ(track["metadata"]["train_searches"], 12);
  EXPECT_EQ(track["metadata"]["val_searches"], 4);
  ASSERT_EQ(track["metadata"]["val_threshold_sweep"].size(), 3u);
  const double threshold = track["stop_threshold"].get<double>();
  EXPECT_TRUE(threshold == 0.3 || threshold == 0.2 || threshold == 0.6) << threshold;
  o = eval("--benchmark " + path("bench") + " --split test --policy random --detector learned --stop tracked "
           "--detector-model " + path("det.json") + " --track-model " + path("track1.json") + " --out " + path("r.json") +
           " --episodes " + path("tracked.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("stop tracked"), std::string::npos) << o.out;
  const auto tracked = nlohmann::json::parse(slurp(dir / "r.json"));
  EXPECT_EQ(tracked["stop"], "tracked");
  EXPECT_EQ(tracked["stop_threshold"].get<double>(), threshold);  // the track model's, chosen on val
  EXPECT_EQ(tracked["episodes"], 4);
  EXPECT_EQ(tracked["oracle_diagnostic"], false);
  // Refused: a track model beside another detector file, a config without searches, the
  // tracked stop on the truth's detector.
  write("det_other.json", slurp(dir / "det.json") + " ");
  o = eval("--benchmark " + path("bench") + " --split test --policy random --detector learned --stop tracked "
           "--detector-model " + path("det_other.json") + " --track-model " + path("track1.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find(path("track1.json") + ": field 'detector_hash': fitted with detector "), std::string::npos) << o.err;
  write("track_bad.yaml", "track: {max_tracks: 3}\n");
  o = run("--track --benchmark " + path("bench") + " --model " + path("det.json") + " --config " + path("track_bad.yaml"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: " + path("track_bad.yaml") +
                       ": key 'searches': missing (the planner's logged searches of the train split)\n");
  o = eval("--benchmark " + path("bench") + " --detector gt --stop tracked");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop tracked needs --detector learned: the controller scores the learned detector's own "
                   "detections\n");
  // The same splits in world 2: the world-1 model is refused by every tool with one line,
  // and --method looks in models/world2/, naming the command for what is missing.
  write("bench2.yaml", slurp(dir / "bench.yaml") + "world: 2\n");
  o = run_captured(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + path("bench2.yaml") + " --out " +
                       path("bench2"),
                   dir);
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(slurp(dir / "bench2" / "manifest.json").find("\"world\": 2"), std::string::npos);
  const std::string refused = path("det.json") + ": field 'world': fitted on world 1, but " + path("bench2") +
                              " is world 2 (use that world's models, e.g. models/world2/detector.json, or fit one: "
                              "aos_fit_detector --benchmark " + path("bench2") + ")\n";
  o = run("--benchmark " + path("bench2") + " --evaluate --model " + path("det.json") + " --split val");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_fit_detector: " + refused);
  o = eval("--benchmark " + path("bench2") + " --split test --policy none --detector learned --stop learned "
           "--detector-model " + path("det.json"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + refused);
  o = eval("--benchmark " + path("bench2") + " --split test --method nd");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: method nd on world 2: no model models/world2/detector.json (fit it: aos_fit_detector "
                   "--benchmark " + path("bench2") + " --out models/world2/detector.json)\n");
  o = eval("--benchmark " + path("bench") + " --split test --method nd --noise-multiplier 0.5");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --noise-multiplier: applies to a world-2 benchmark only\n");
}

}  // namespace
}  // namespace aos::testing_support
