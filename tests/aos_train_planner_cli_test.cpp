// aos_train_planner end to end on a tiny benchmark: pretraining, A2C from its weights,
// the same bytes on 1 and 2 threads, a run killed with SIGKILL and resumed giving the
// uninterrupted run's bytes, aos_eval --policy learned, and every bad input as one line
// with exit code 2.
#include <signal.h>

#include <chrono>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "src/common/fnv1a.h"
#include "tests/cli_test_support.h"

namespace aos::testing_support {
namespace {

using aos::fnv1a_64;

const std::string kDetector = std::string(AOS_SOURCE_DIR) + "/models/detector.json";

// A small network and budget: 12 A2C updates of 4 environments x 5 steps.
const char* kTinyConfig =
    "network: {visual: 16, word: 8, hidden: 12, time: 4}\n"
    "a2c: {envs: 4, chunks: 2, rollout: 5, env_steps: 240, checkpoint_every: 3, val_episodes: 2}\n"
    "pretrain: {bc_epochs: 1, dagger_rounds: 1, dagger_episodes: 6, dagger_epochs: 1, rollout_max_steps: 8, batch: 4}\n";

class TrainPlannerCli : public CliTest {
 protected:
  TrainPlannerCli() : CliTest(AOS_TRAIN_PLANNER_BINARY) {}

  static void SetUpTestSuite() {
    fs::create_directories(bench_dir());
    std::ofstream(bench_dir() / "bench.yaml")
        << "splits:\n  train: {rooms: [1, 2], samples: 12, fixed_start: false, max_oracle_length: 60}\n"
           "  val: {rooms: [21, 25], samples: 4}\n  test: {rooms: [26, 30], samples: 4}\n";
    const Outcome o = run_captured(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " +
                                       (bench_dir() / "bench.yaml").string() + " --out " + (bench_dir() / "b").string(),
                                   bench_dir());
    ASSERT_EQ(o.code, 0) << o.err;
  }
  static void TearDownTestSuite() { fs::remove_all(bench_dir()); }
  static fs::path bench_dir() { return fs::temp_directory_path() / ("aos_planner_bench_" + std::to_string(::getpid())); }

  std::string path(const std::string& name) const { return (dir / name).string(); }
  std::string common() const {
    return "--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector + " --config " +
           path("tiny.yaml");
  }
  Outcome eval(const std::string& args) { return run_captured(std::string(AOS_EVAL_BINARY) + " " + args, dir); }
};

TEST_F(TrainPlannerCli, PretrainA2cDeterminismKillResumeAndEvaluation) {
  write("tiny.yaml", kTinyConfig);
  Outcome o = run(common() + " --pretrain --out " + path("pre.bin") + " --benchmark-config " +
                  (bench_dir() / "bench.yaml").string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("bc: 12 sequences"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("dagger: "), std::string::npos) << o.out;
  for (const char* f : {"pre.bin", "pre.bin.ckpt", "pre_curves.csv", "pre_curves.png"}) EXPECT_TRUE(fs::exists(dir / f)) << f;

  // A2C from the pretrained weights: the same bytes on 2 and 1 threads.
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("a.bin") + " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("a2c checkpoint: update 12, 240 env steps"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("a2c profile"), std::string::npos) << o.out;
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("b.bin") + " --threads 1");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "a.bin"), slurp(dir / "b.bin"));
  const std::string curves = slurp(dir / "a_curves.csv");
  EXPECT_EQ(curves.rfind("stage,env_steps,updates,seconds,mean_return,success_rate,mean_length,val_recall_30\n", 0), 0u);
  EXPECT_NE(curves.find("\na2c,240,12,"), std::string::npos) << curves;

  // Two runs' curves in one picture.
  o = run("--compare-curves pre=" + path("pre_curves.csv") + " a2c=" + path("a_curves.csv") + " --out " + path("cmp.png"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_GT(fs::file_size(dir / "cmp.png"), 1000u);
  o = run("--compare-curves bad=" + path("tiny.yaml") + " --out " + path("cmp2.png"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: " + path("tiny.yaml") + ":1: not a learning-curve CSV header\n");

  // Stopped after 5 updates (checkpoint at 3), resumed: the uninterrupted run's bytes.
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("s.bin") + " --stop-after-updates 5");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_FALSE(fs::exists(dir / "s.bin"));
  // The checkpoint's weights as a model (stage a2c, 3 updates).
  o = run("--export-checkpoint " + path("s.bin.ckpt") + " --out " + path("s3.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("wrote " + path("s3.bin") + " (stage a2c, 60 env steps"), std::string::npos) << o.out;
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("s.bin") + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("resumed from " + path("s.bin.ckpt") + " at update 3"), std::string::npos) << o.out;
  EXPECT_EQ(slurp(dir / "a.bin"), slurp(dir / "s.bin"));

  // A real run killed with SIGKILL once its first checkpoint exists, then resumed.
  write("long.yaml",
        "network: {visual: 16, word: 8, hidden: 12, time: 4}\n"
        "a2c: {envs: 4, chunks: 2, rollout: 5, env_steps: 1200, checkpoint_every: 3, val_episodes: 2}\n"
        "pretrain: {bc_epochs: 1, dagger_rounds: 1, dagger_episodes: 6, dagger_epochs: 1, rollout_max_steps: 8, "
        "batch: 4}\n");
  const std::string long_common = "--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector +
                                  " --config " + path("long.yaml") + " --init " + path("pre.bin");
  o = run(long_common + " --out " + path("full.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  const std::string cmd = std::string(AOS_TRAIN_PLANNER_BINARY) + " " + long_common + " --out " + path("k.bin") +
                          " >/dev/null 2>&1 & echo $! > " + path("pid");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(dir / "k.bin.ckpt") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const pid_t pid = std::stoi(slurp(dir / "pid"));
  ASSERT_TRUE(fs::exists(dir / "k.bin.ckpt"));
  ASSERT_EQ(::kill(pid, SIGKILL), 0) << "the run ended before it could be killed";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(fs::exists(dir / "k.bin"));  // no final model from a killed run
  o = run(long_common + " --out " + path("k.bin") + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("resumed from"), std::string::npos) << o.out;
  EXPECT_EQ(slurp(dir / "full.bin"), slurp(dir / "k.bin"));

  // The trained planner in Algorithm 1 (learned detector, stop and planner).
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + kDetector + " --planner-model " + path("a.bin") + " --out " + path("r.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("policy learned, detector learned, stop learned (learned agent: no ground truth)"),
            std::string::npos) << o.out;
  // The same row by name, from a models folder holding these files: the same episodes, and
  // the report says which method and files it was.
  fs::create_directories(dir / "m");
  fs::copy_file(kDetector, dir / "m" / "detector.json");
  fs::copy_file(dir / "a.bin", dir / "m" / "planner.bin");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + kDetector + " --planner-model " + path("a.bin") + " --episodes " + path("r.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --method csasr --models " + path("m") +
           " --out " + path("m.json") + " --episodes " + path("m.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.out.rfind("method csasr: split test, policy learned, detector learned, stop learned", 0), 0u) << o.out;
  EXPECT_EQ(slurp(dir / "m.jsonl"), slurp(dir / "r.jsonl"));
  const std::string method_report = slurp(dir / "m.json");
  EXPECT_EQ(method_report.rfind("{\n \"method\": \"csasr\",\n \"split\": \"test\"", 0), 0u) << method_report;
  EXPECT_NE(method_report.find("\"planner\": {\n   \"path\": \"" + path("m") + "/planner.bin\",\n   \"hash\": \""),
            std::string::npos) << method_report;
  // Pictures of its searches (Figure 7): one PNG per chosen episode, named in figures.json.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --method csasr --models " + path("m") +
           " --figures " + path("fig") + " --figure-episodes 2");
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json figures = nlohmann::json::parse(slurp(dir / "fig" / "figures.json"));
  EXPECT_EQ(figures["budget"], 30);
  ASSERT_EQ(figures["episodes"].size(), 2u);
  for (const auto& e : figures["episodes"]) {
    EXPECT_GT(fs::file_size(dir / "fig" / e["png"].get<std::string>()), 10000u) << e;
  }
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method csasr --models " + path("m") +
           " --figure-episodes 2");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --figure-episodes: applies with --figures DIR or --occlusion DIR only\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method csasr --models " + path("m") + " --figures " +
           path("fig") + " --figure-episodes 0");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --figure-episodes: must be in 1..100, got 0\n");
  // gt-csasr is the same planner with the truth's stop, labelled a diagnostic.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --method gt-csasr --models " + path("m"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("stop gt (ORACLE DIAGNOSTIC: reads ground truth)"), std::string::npos) << o.out;
  // A method whose model is not in the folder, a checkpoint in a model's place, and an A2C
  // planner where the NC-CSASR one (with its stop action) should be.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method asr --models " + path("m"));
  EXPECT_EQ(o.code, 2);
  // It names the command that trains the missing model (for the benchmark's world).
  EXPECT_EQ(o.err, "aos_eval: method asr on world 1: no model " + path("m") + "/asr.bin (train it: aos_train_planner --benchmark " +
                       (bench_dir() / "b").string() + " --config configs/planner_asr.yaml --detector-model " + path("m") +
                       "/detector.json --out " + path("m") +
                       "/asr.bin, after its imitation stage (--pretrain, then --init); docs/planner.md)\n");
  fs::copy_file(dir / "s.bin.ckpt", dir / "m" / "asr.bin");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method asr --models " + path("m"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("m") + "/asr.bin: not a planner model: it is a planner checkpoint ('AOSPCKP1', "
                   "not 'AOSPLNR1')\n");
  fs::copy_file(dir / "a.bin", dir / "m" / "nc_csasr.bin");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method nc-csasr --models " + path("m"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop policy: " + path("m") + "/nc_csasr.bin has no stop action (trained with "
                   "stop_action: false)\n");
  // --method and the flags it sets are exclusive; names are checked.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method csasr --planner-model " + path("a.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --method csasr sets the policy, detector, stop and models itself: drop --planner-model "
                   "(or drop --method)\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --method CSASR");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err.rfind("aos_eval: unknown method 'CSASR' (known: nd, ra, oracle, csasr, asr, nc-csasr, gt-csasr, ", 0), 0u)
      << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1);
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --models " + path("m"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --models: applies to --method only (else --detector-model, --planner-model)\n");
  o = eval("--list-methods --models " + path("m"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("\ncsasr "), std::string::npos) << o.out;
  EXPECT_NE(o.out.find(path("m") + "/planner.bin\n"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find(path("m") + "/lambda/lambda_1e-2.bin (missing)\n"), std::string::npos) << o.out;
  o = eval("--list-methods --json --models " + path("m"));
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json listed = nlohmann::json::parse(o.out);
  ASSERT_GE(listed.size(), 12u);
  EXPECT_EQ(listed[0]["name"], "nd");
  EXPECT_TRUE(listed[0]["planner_model"].is_null());
  bool seen_csasr = false;
  for (const auto& m : listed) {
    if (m["name"] != "csasr") continue;
    seen_csasr = true;
    EXPECT_EQ(m["planner_model"], path("m") + "/planner.bin");
    EXPECT_EQ(m["model_present"], true);
    EXPECT_EQ(m["config"], "configs/planner.yaml");
  }
  EXPECT_TRUE(seen_csasr);
  o = eval("--json");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --json: applies to --list-methods only\n");

  // The planner's features come from its own detector: another detector file is refused.
  write("other_detector.json", slurp(kDetector) + "\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + path("other_detector.json") + " --planner-model " + path("a.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("aos_eval: " + path("a.bin") + ": field 'detector_model_hash': "), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1);
  // So are the shipped baselines that read the detector (each names why).
  const std::pair<const char*, const char*> baselines[] = {{"dnn-rl", "dnn_rl.bin"}, {"dqn", "dqn.bin"}, {"cmp", "cmp.bin"}};
  for (const auto& [policy, file] : baselines) {
    const std::string model_path = std::string(AOS_SOURCE_DIR) + "/models/baselines/" + file;
    o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy " + policy + " --detector learned --stop learned "
             "--detector-model " + path("other_detector.json") + " --planner-model " + model_path);
    EXPECT_EQ(o.code, 2) << policy;
    EXPECT_EQ(o.err.rfind("aos_eval: " + model_path + ": field 'detector_model_hash': ", 0), 0u) << o.err;
    EXPECT_NE(o.err.find(" hashes to "), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  }
  // ...unless the mismatch is allowed: then the run is a diagnostic, and says so on its
  // first lines and in its report.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + path("other_detector.json") + " --planner-model " + path("a.bin") +
           " --allow-detector-mismatch --T 5 --out " + path("mismatch.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.out.find("\nDIAGNOSTIC, detector mismatch allowed: " + path("a.bin") + ": field 'detector_model_hash': "),
            o.out.find('\n'))
      << o.out;
  const nlohmann::json mismatch = nlohmann::json::parse(slurp(dir / "mismatch.json"));
  EXPECT_EQ(mismatch["diagnostic"].get<std::string>().rfind("detector mismatch allowed: " + path("a.bin"), 0), 0u)
      << mismatch.dump();
  EXPECT_NE(mismatch["diagnostic"].get<std::string>().find(" hashes to "), std::string::npos);
  // A matching pair is no diagnostic, allowed or not.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + kDetector + " --planner-model " + path("a.bin") +
           " --allow-detector-mismatch --T 5 --out " + path("match.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.out.find("DIAGNOSTIC"), std::string::npos) << o.out;
  EXPECT_FALSE(nlohmann::json::parse(slurp(dir / "match.json")).contains("diagnostic"));
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy learned --detector learned --stop policy "
           "--detector-model " + kDetector + " --planner-model " + path("a.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop policy: " + path("a.bin") + " has no stop action (trained with stop_action: false)\n");
  // A truncated model.
  const std::string model = slurp(dir / "a.bin");
  write("cut.bin", model.substr(0, model.size() - 100));
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy learned --detector learned --stop learned "
           "--detector-model " + kDetector + " --planner-model " + path("cut.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("cut.bin") + ": checksum mismatch: the file is truncated or corrupted\n");
}

// The CNN planner (encoder 5) through both stages' tools: its pretraining and A2C, the
// same bytes on 1 and 2 threads and after a stop and --resume, format 2, and aos_eval
// --occlusion's pictures (and its refusal of a planner without the CNN).
TEST_F(TrainPlannerCli, CnnPlannerTrainsResumesAndDrawsWhatItLooksAt) {
  write("tiny.yaml", std::string(kTinyConfig) + "encoder: 5\n");
  Outcome o = run(common() + " --pretrain --out " + path("pre.bin") + " --benchmark-config " +
                  (bench_dir() / "bench.yaml").string() + " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("bc: 12 sequences"), std::string::npos) << o.out;
  const std::string header = slurp(dir / "pre.bin").substr(16, 400);
  EXPECT_NE(header.find("\"format_version\":2"), std::string::npos) << header;
  EXPECT_NE(header.find("\"image_channels\":3"), std::string::npos) << header;
  // The same bytes on 1 thread; and a pretraining killed after its first checkpoint
  // (behaviour cloning) resumes, its images kept a byte a value, to the same bytes.
  o = run(common() + " --pretrain --out " + path("pre1.bin") + " --benchmark-config " +
          (bench_dir() / "bench.yaml").string() + " --threads 1");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "pre1.bin"), slurp(dir / "pre.bin"));
  write("rounds.yaml", std::string(kTinyConfig) + "encoder: 5\n" +
                           "pretrain: {bc_epochs: 1, dagger_rounds: 2, dagger_episodes: 12, dagger_epochs: 1, "
                           "rollout_max_steps: 8, batch: 4}\n");
  const std::string rounds = "--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector +
                             " --config " + path("rounds.yaml") + " --pretrain --benchmark-config " +
                             (bench_dir() / "bench.yaml").string();
  o = run(rounds + " --out " + path("full.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  const std::string cmd = std::string(AOS_TRAIN_PLANNER_BINARY) + " " + rounds + " --out " + path("k.bin") +
                          " >/dev/null 2>&1 & echo $! > " + path("pid");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(dir / "k.bin.ckpt") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(fs::exists(dir / "k.bin.ckpt"));
  ASSERT_EQ(::kill(std::stoi(slurp(dir / "pid")), SIGKILL), 0) << "the run ended before it could be killed";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  o = run(rounds + " --out " + path("k.bin") + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("resumed pretraining from"), std::string::npos) << o.out;
  EXPECT_EQ(slurp(dir / "full.bin"), slurp(dir / "k.bin"));
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("a.bin") + " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("s.bin") + " --stop-after-updates 5 --threads 1");
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(common() + " --init " + path("pre.bin") + " --out " + path("s.bin") + " --resume --threads 1");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "a.bin"), slurp(dir / "s.bin"));
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + kDetector + " --planner-model " + path("a.bin") + " --occlusion " +
           path("occ") + " --figure-episodes 2");
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json index = nlohmann::json::parse(slurp(dir / "occ" / "occlusion.json"));
  EXPECT_EQ(index["patch"], 12);
  ASSERT_EQ(index["episodes"].size(), 2u);
  for (const auto& e : index["episodes"]) {
    const std::string png = slurp(dir / "occ" / e["png"].get<std::string>());
    EXPECT_GT(png.size(), 10000u) << e;
    EXPECT_EQ(png.substr(1, 3), "PNG");
  }
  // The fixed-feature planner has no image to occlude: refused before the run.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --detector-model " + kDetector + " --planner-model " + std::string(AOS_SOURCE_DIR) +
           "/models/planner.bin --occlusion " + path("occ2"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --occlusion: " + std::string(AOS_SOURCE_DIR) +
                       "/models/planner.bin has no CNN encoder over the camera image (--method csasr-cnn has)\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy random --detector learned --stop "
           "learned --detector-model " + kDetector + " --occlusion " + path("occ2"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --occlusion: needs a learned planner (--method csasr-cnn), not policy random\n");
}

// The shipped DNN-RL and CMP rows end to end through aos_eval: each search moves, stays
// within the budget, and the same command gives the same log.
TEST_F(TrainPlannerCli, ShippedDnnRlAndCmpSearchEndToEnd) {
  for (const std::string method : {"dnn-rl", "cmp"}) {
    const std::string args = "--benchmark " + (bench_dir() / "b").string() + " --split val --T 30 --method " + method +
                             " --models " + std::string(AOS_SOURCE_DIR) + "/models --threads 2 --episodes ";
    Outcome o = eval(args + path(method + "_1.jsonl"));
    ASSERT_EQ(o.code, 0) << method << ": " << o.err;
    o = eval(args + path(method + "_2.jsonl"));
    ASSERT_EQ(o.code, 0) << method << ": " << o.err;
    const std::string log = slurp(dir / (method + "_1.jsonl"));
    EXPECT_EQ(log, slurp(dir / (method + "_2.jsonl"))) << method;
    std::istringstream lines(log);
    int episodes = 0, moves = 0;
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json e = nlohmann::json::parse(line);
      ++episodes;
      EXPECT_LE(e["actions"].size(), 30u) << method;
      EXPECT_LE(e["steps"].size(), 31u) << method;
      for (const auto& a : e["actions"]) moves += a.get<std::string>().rfind("Move", 0) == 0;
    }
    EXPECT_EQ(episodes, 4) << method;
    EXPECT_GE(moves, 1) << method << " never moved";
  }
}

// aos_eval --verify-model: each shipped kind read whole and named; a cut file, a checkpoint
// and a file of no AOS kind are refused with one line (what reproduce --resume trusts).
TEST_F(TrainPlannerCli, VerifyModelNamesEveryKindAndRefusesBadFiles) {
  const std::string m = std::string(AOS_SOURCE_DIR) + "/models/";
  Outcome o = eval("--verify-model " + m + "detector.json " + m + "track.json " + m + "planner.bin " + m +
                   "baselines/dqn.bin " + m + "baselines/dnn_rl.bin " + m + "baselines/cmp.bin");
  ASSERT_EQ(o.code, 0) << o.err;
  for (const std::string what : {"detector.json: detector model (world 1), config hash ", "track.json: track model, config hash ",
                                 "planner.bin: planner model (stage a2c, ", "dqn.bin: DQN model (", "dnn_rl.bin: DNN-RL model (",
                                 "cmp.bin: CMP model ("}) {
    EXPECT_NE(o.out.find(what), std::string::npos) << what << "\n" << o.out;
  }
  const std::string planner = slurp(m + "planner.bin");
  write("cut.bin", planner.substr(0, planner.size() / 2));
  o = eval("--verify-model " + path("cut.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("cut.bin") + ": checksum mismatch: the file is truncated or corrupted\n");
  // A checkpoint is not a model: its magic, with a valid checksum over the bytes.
  std::string ckpt = "AOSPCKP1" + planner.substr(8, planner.size() - 16);
  const std::uint64_t sum = fnv1a_64(ckpt);
  ckpt.append(reinterpret_cast<const char*>(&sum), 8);
  write("x.ckpt", ckpt);
  o = eval("--verify-model " + path("x.ckpt"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("x.ckpt") + ": a planner checkpoint, not a model\n");
  write("junk.bin", "not a model at all");
  o = eval("--verify-model " + path("junk.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: " + path("junk.bin") + ": not an AOS model file (unknown first bytes)\n");
}

TEST_F(TrainPlannerCli, BadInputsExitTwoWithOneLine) {
  write("tiny.yaml", kTinyConfig);
  write("bad.yaml", "a2c: {rollout: 0}\n");
  Outcome o = run("--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector + " --config " +
                  path("bad.yaml"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: " + path("bad.yaml") + ": key 'a2c.rollout': must be in 1..10000, got 0\n");
  o = run(common() + " --out " + path("none.bin") + " --resume");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: " + path("none.bin.ckpt") + ": cannot open for reading\n");
  // A second run on an output that another process writes (flock(1) holds its lock here):
  // refused before it trains or writes anything.
  o = run_captured("flock " + path("busy.bin.lock") + " " + AOS_TRAIN_PLANNER_BINARY + " " + common() + " --out " +
                       path("busy.bin"),
                   dir);
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: " + path("busy.bin") + ": another run is writing it (a process holds " +
                       path("busy.bin.lock") + "); wait for it to end, or write elsewhere\n");
  EXPECT_FALSE(fs::exists(dir / "busy.bin.ckpt"));
  EXPECT_FALSE(fs::exists(dir / "busy.bin"));
  // The shipped benchmark config is not the one the tiny benchmark was made with.
  o = run(common() + " --pretrain --out " + path("p.bin") + " --benchmark-config " + AOS_SOURCE_DIR +
          "/configs/benchmark.yaml");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("manifest.json: field 'config_hash': "), std::string::npos) << o.err;
  write("nc.yaml", std::string(kTinyConfig) + "stop_action: true\n");
  o = run("--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector + " --config " +
          path("nc.yaml") + " --pretrain --out " + path("p.bin") + " --benchmark-config " +
          (bench_dir() / "bench.yaml").string());
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: --pretrain: the expert has no stop action; pretrain with stop_action: false\n");
  // --init with another network shape.
  write("big.yaml", "network: {visual: 16, word: 8, hidden: 20, time: 4}\na2c: {envs: 4, chunks: 2, env_steps: 20}\n");
  o = run("--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector + " --config " +
          path("big.yaml") + " --out " + path("init.bin") + " --env-steps 0");
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(common() + " --init " + path("init.bin") + " --out " + path("x.bin"));
  EXPECT_EQ(o.code, 2);
  const std::string shape_error =
      "aos_train_planner: --init: the model's network shape differs from the config's (encoder, hidden, sizes or "
      "stop action)\n";
  EXPECT_EQ(o.err, shape_error);
  // ... or with the other observation features: a tiny A2C run with the spatial memory
  // (version 2, 104 floats) trains, and its model cannot start a version-1 run.
  write("v2.yaml", std::string(kTinyConfig) + "encoder: 2\n");
  o = run("--benchmark " + (bench_dir() / "b").string() + " --detector-model " + kDetector + " --config " +
          path("v2.yaml") + " --out " + path("v2.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(slurp(dir / "v2.bin").find("\"encoder_version\":2"), std::string::npos);
  // It searches in Algorithm 1 (the memory is rebuilt from the frames at inference), here
  // with the controller's stop threshold raised.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --stop-threshold 0.4 --detector-model " + kDetector + " --planner-model " + path("v2.bin") +
           " --out " + path("v2.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(slurp(dir / "v2.json").find("\"stop_threshold\": 0.4"), std::string::npos);
  EXPECT_NE(slurp(dir / "v2.json").find("\"planner_temperature\": 1.0"), std::string::npos);
  // A sharper policy (softmax of logits / 0.5), recorded in the report.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --planner-temperature 0.5 --detector-model " + kDetector + " --planner-model " + path("v2.bin") +
           " --out " + path("v2t.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(slurp(dir / "v2t.json").find("\"planner_temperature\": 0.5"), std::string::npos);
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --split test --policy learned --detector learned --stop "
           "learned --planner-actions greedy --planner-temperature 0.5 --detector-model " + kDetector +
           " --planner-model " + path("v2.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --planner-temperature: applies to --policy learned with --planner-actions sample only\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy learned --detector learned --stop learned "
           "--planner-temperature 0 --detector-model " + kDetector + " --planner-model " + path("v2.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --planner-temperature: must be in (0, 100], got 0.000000\n");
  // The loop breaker's epsilon belongs to dqn and dnn-rl, the action rule to learned and cmp.
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy learned --detector learned --stop learned "
           "--test-epsilon 0.1 --detector-model " + kDetector + " --planner-model " + path("v2.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --test-epsilon: applies to --policy dqn and dnn-rl only\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy dqn --detector learned --stop learned "
           "--test-epsilon 2 --detector-model " + kDetector + " --planner-model " + std::string(AOS_SOURCE_DIR) +
           "/models/baselines/dqn.bin");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --test-epsilon: must be in [0, 1], got 2.000000\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy dqn --detector learned --stop learned "
           "--planner-actions greedy --detector-model " + kDetector + " --planner-model " + std::string(AOS_SOURCE_DIR) +
           "/models/baselines/dqn.bin");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --planner-actions: applies to --policy learned and cmp only\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy random --detector learned --stop learned "
           "--stop-threshold 1.5 --detector-model " + kDetector);
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop-threshold: must be in (0, 1), got 1.500000\n");
  o = eval("--benchmark " + (bench_dir() / "b").string() + " --policy random --detector gt --stop gt --stop-threshold 0.3");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_eval: --stop-threshold: applies to --stop learned or tracked only (the gt stop is IoU > 0.25 by definition)\n");
  o = run(common() + " --init " + path("v2.bin") + " --out " + path("x.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, shape_error);
  o = run("--export-checkpoint " + path("tiny.yaml") + " --out " + path("e.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: " + path("tiny.yaml") +
                       ": not a planner checkpoint (it does not start with 'AOSPCKP1')\n");
  o = run("--out " + path("e.bin"));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: --benchmark: required (the folder made by aos_make_benchmark)\n");
  o = run(common() + " --threads 0");
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_train_planner: --threads: must be >= 1, got 0\n");
}

}  // namespace
}  // namespace aos::testing_support
