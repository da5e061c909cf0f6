// The tools under `mpirun -np K` (docs/scaling.md) on a tiny benchmark: the collectives on
// real ranks (tests/mpi_probe.cpp), and for each tool the bytes of one process:
// aos_make_benchmark, aos_eval, aos_fit_detector, aos_train_planner (pretraining and
// A2C, K = 1, 2 and 4, resumed on another K) and aos_train_baseline (DQN, DNN-RL); a rank killed with SIGKILL ends the job
// without a hang and its checkpoint resumes to the uninterrupted run's bytes. Skipped, with
// the reason, in a build without MPI or where mpirun is missing.
#include <signal.h>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "tests/cli_test_support.h"

namespace aos::testing_support {
namespace {

const std::string kDetector = std::string(AOS_SOURCE_DIR) + "/models/detector.json";

// Four chunks so that 1, 2 and 4 ranks can share them; 12 updates of 4 x 5 steps.
const char* kTinyPlanner =
    "network: {visual: 16, word: 8, hidden: 12, time: 4}\n"
    "a2c: {envs: 4, chunks: 4, rollout: 5, env_steps: 240, checkpoint_every: 3, val_episodes: 2}\n"
    "pretrain: {bc_epochs: 1, dagger_rounds: 1, dagger_episodes: 6, dagger_epochs: 1, rollout_max_steps: 8, batch: 4}\n";

std::string launcher(int ranks) {
  // As root (CI) Open MPI wants both variables; --oversubscribe: more ranks than cores.
  // `timeout`: a hang fails the test instead of stalling the suite.
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 300 mpirun -np " + std::to_string(ranks) +
         " --oversubscribe ";
}

class MpiCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!usable()) return;
    fs::create_directories(bench_dir());
    std::ofstream(bench_dir() / "bench.yaml")
        << "splits:\n  train: {rooms: [1, 2], samples: 12, fixed_start: false, max_oracle_length: 60}\n"
           "  val: {rooms: [21, 25], samples: 4}\n  test: {rooms: [26, 30], samples: 5}\n";
    const Outcome o = run_captured(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " +
                                       (bench_dir() / "bench.yaml").string() + " --out " + (bench_dir() / "b").string(),
                                   bench_dir());
    ASSERT_EQ(o.code, 0) << o.err;
  }
  static void TearDownTestSuite() { fs::remove_all(bench_dir()); }
  static fs::path bench_dir() { return fs::temp_directory_path() / ("aos_mpi_bench_" + std::to_string(::getpid())); }
  static bool usable() { return AOS_MPI_BUILT && std::system("command -v mpirun >/dev/null 2>&1") == 0; }

  void SetUp() override {
    if (!AOS_MPI_BUILT) GTEST_SKIP() << "this build has no MPI (configured with AOS_MPI=OFF or without libopenmpi-dev)";
    if (!usable()) GTEST_SKIP() << "mpirun is not on PATH (install openmpi-bin: scripts/install-deps does)";
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  fs::path dir = fs::temp_directory_path() / ("aos_mpi_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::string path(const std::string& name) const { return (dir / name).string(); }
  std::string bench() const { return (bench_dir() / "b").string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir / name) << text; }
  // `ranks` 0: no launcher at all (the plain single process).
  Outcome run(int ranks, const std::string& binary, const std::string& args) const {
    return run_captured((ranks == 0 ? std::string() : launcher(ranks)) + binary + " " + args, dir);
  }
  std::string planner_args() const {
    return "--benchmark " + bench() + " --detector-model " + kDetector + " --config " + path("tiny.yaml") +
           " --threads 1";
  }
};

TEST_F(MpiCli, CollectivesOnRealRanksGiveTheSingleProcessBits) {
  for (int ranks : {2, 3}) {
    const Outcome o = run(ranks, AOS_MPI_PROBE_BINARY, "");
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_NE(o.out.find("mpi_probe: ok " + std::to_string(ranks) + " ranks"), std::string::npos) << o.out;
  }
}

TEST_F(MpiCli, BenchmarkGenerationHasTheSingleProcessBytes) {
  Outcome o = run(0, AOS_MAKE_BENCHMARK_BINARY,
                  "--config " + (bench_dir() / "bench.yaml").string() + " --out " + path("one") + " --threads 2");
  ASSERT_EQ(o.code, 0) << o.err;
  for (int ranks : {2, 3}) {
    const std::string out = path("k" + std::to_string(ranks));
    o = run(ranks, AOS_MAKE_BENCHMARK_BINARY,
            "--config " + (bench_dir() / "bench.yaml").string() + " --out " + out + " --threads 1");
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_NE(o.out.find("21 samples"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find(std::to_string(ranks) + " ranks"), std::string::npos) << o.out;
    for (const char* f : {"samples.jsonl", "manifest.json"}) {
      EXPECT_EQ(slurp(fs::path(out) / f), slurp(dir / "one" / f)) << f << " with " << ranks << " ranks";
    }
  }
}

TEST_F(MpiCli, EvaluationMergesToTheSingleProcessReportAndLog) {
  const std::string args = "--benchmark " + bench() + " --split train --policy random --detector learned --stop learned "
                           "--detector-model " + kDetector + " --threads 1";
  Outcome o = run(0, AOS_EVAL_BINARY, args + " --out " + path("one.json") + " --episodes " + path("one.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(2, AOS_EVAL_BINARY, args + " --out " + path("two.json") + " --episodes " + path("two.jsonl"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("12 episodes"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("on 2 ranks"), std::string::npos) << o.out;
  // (EXPECT_TRUE: a failure would print two whole logs.)
  EXPECT_TRUE(slurp(dir / "two.jsonl") == slurp(dir / "one.jsonl")) << "the episode logs differ";
  EXPECT_TRUE(slurp(dir / "two.json") == slurp(dir / "one.json")) << "the reports differ";
  EXPECT_GT(fs::file_size(dir / "one.jsonl"), 1000u);
  // An error on every rank ends the job with the tool's exit code and its one-line message.
  o = run(2, AOS_EVAL_BINARY, "--benchmark " + path("missing") + " --split train");
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("aos_eval: "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("missing/samples.jsonl"), std::string::npos) << o.err;
}

TEST_F(MpiCli, DetectorFitOnTwoRanksIsTheSingleProcessModel) {
  write("det.yaml",
        "views: {oracle_path: 2, viewpoint: 1, random_walk: 1, random_walk_steps: 4, random_free: 1}\n"
        "classifier: {hidden: 8, max_iterations: 20}\nbox_head: {max_iterations: 5}\n"
        "controller: {hidden: 4, max_iterations: 20}\n");
  const std::string args = "--benchmark " + bench() + " --config " + path("det.yaml") + " --threads 1 --out ";
  Outcome o = run(0, AOS_FIT_DETECTOR_BINARY, args + path("one.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(2, AOS_FIT_DETECTOR_BINARY, args + path("two.json"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("on 2 ranks"), std::string::npos) << o.out;
  // Byte for byte: the model holds no wall time (the planners record its file hash).
  EXPECT_EQ(slurp(dir / "one.json"), slurp(dir / "two.json"));
}

TEST_F(MpiCli, PlannerTrainingHasTheSameBytesOnOneTwoAndFourRanks) {
  write("tiny.yaml", kTinyPlanner);
  const std::string pretrain = " --pretrain --benchmark-config " + (bench_dir() / "bench.yaml").string();
  Outcome o = run(0, AOS_TRAIN_PLANNER_BINARY, planner_args() + pretrain + " --out " + path("pre1.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(2, AOS_TRAIN_PLANNER_BINARY, planner_args() + pretrain + " --out " + path("pre2.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("x 2 ranks"), std::string::npos) << o.out;
  EXPECT_EQ(slurp(dir / "pre2.bin"), slurp(dir / "pre1.bin"));

  const std::string init = " --init " + path("pre1.bin");
  o = run(0, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("a1.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  for (int ranks : {1, 2, 4}) {
    const std::string out = path("a" + std::to_string(ranks) + "k.bin");
    o = run(ranks, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + out);
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_EQ(slurp(out), slurp(dir / "a1.bin")) << ranks << " ranks";
  }
  // Stopped on 2 ranks, resumed on 1 (and the reverse): the uninterrupted bytes.
  o = run(2, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("r.bin") + " --stop-after-updates 6");
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(0, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("r.bin") + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "r.bin"), slurp(dir / "a1.bin"));
  o = run(0, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("s.bin") + " --stop-after-updates 3");
  ASSERT_EQ(o.code, 0) << o.err;
  o = run(4, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("s.bin") + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "s.bin"), slurp(dir / "a1.bin"));
  // More ranks than chunks: one line, exit 2.
  o = run(5, AOS_TRAIN_PLANNER_BINARY, planner_args() + init + " --out " + path("x.bin"));
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("4 chunks cannot be shared by 5 ranks"), std::string::npos) << o.err;
}

TEST_F(MpiCli, BaselineTrainingHasTheSameBytesOnTwoRanks) {
  write("dqn.yaml",
        "method: dqn\nnetwork: {stack: 3, hidden: 16}\n"
        "dqn: {envs: 4, steps_per_iteration: 4, env_steps: 96, replay: 64, warmup: 32, batch: 16, "
        "updates_per_iteration: 2, target_every: 3, checkpoint_every: 32}\n");
  write("dnn_rl.yaml", "method: dnn-rl\nnetwork: {hidden: 8}\nlabels: {episodes: 5, steps: 3}\nfit: {epochs: 2, batch: 8}\n");
  for (const std::string method : {"dqn", "dnn-rl"}) {
    const std::string args = "--method " + method + " --benchmark " + bench() + " --detector-model " + kDetector +
                             " --config " + path(method == "dqn" ? "dqn.yaml" : "dnn_rl.yaml") + " --threads 1 --out ";
    Outcome o = run(0, AOS_TRAIN_BASELINE_BINARY, args + path(method + "1.bin"));
    ASSERT_EQ(o.code, 0) << o.err;
    o = run(2, AOS_TRAIN_BASELINE_BINARY, args + path(method + "2.bin"));
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_EQ(slurp(dir / (method + "2.bin")), slurp(dir / (method + "1.bin"))) << method;
  }
  // CMP's DAgger: the roll-outs dealt out to the ranks, every rank fitting the same bytes.
  write("cmp.yaml", "method: cmp\nnetwork: {planes: 3, iterations: 3}\ndagger: {rounds: 1, episodes: 6, max_steps: 6}\n"
                    "fit: {epochs: 1, batch: 8}\n");
  const std::string cmp = "--method cmp --pretrain --benchmark " + bench() + " --benchmark-config " +
                          (bench_dir() / "bench.yaml").string() + " --detector-model " + kDetector + " --config " +
                          path("cmp.yaml") + " --threads 1 --out ";
  Outcome c = run(0, AOS_TRAIN_BASELINE_BINARY, cmp + path("cmp1.bin"));
  ASSERT_EQ(c.code, 0) << c.err;
  c = run(2, AOS_TRAIN_BASELINE_BINARY, cmp + path("cmp2.bin"));
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(slurp(dir / "cmp2.bin"), slurp(dir / "cmp1.bin"));
  // More ranks than environments: one line, exit 2.
  const Outcome o = run(5, AOS_TRAIN_BASELINE_BINARY, "--method dqn --benchmark " + bench() + " --detector-model " +
                                                       kDetector + " --config " + path("dqn.yaml") + " --out " + path("x.bin"));
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("4 environments cannot be shared by 5 ranks"), std::string::npos) << o.err;
}

// The pid of the process of `binary` that Open MPI started as `rank` (its environment
// holds OMPI_COMM_WORLD_RANK), or -1.
pid_t rank_pid(const std::string& binary, int rank) {
  const std::string wanted = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = slurp(entry.path() / "cmdline");
    if (cmdline.rfind(binary, 0) != 0) continue;
    std::string environ = slurp(entry.path() / "environ");
    for (size_t at = 0; at < environ.size();) {
      const size_t end = environ.find('\0', at);
      if (environ.compare(at, (end == std::string::npos ? environ.size() : end) - at, wanted) == 0) {
        return static_cast<pid_t>(std::stoi(name));
      }
      if (end == std::string::npos) break;
      at = end + 1;
    }
  }
  return -1;
}

TEST_F(MpiCli, AKilledRankEndsTheJobAndItsCheckpointResumes) {
  // 60 updates, a checkpoint every 3: long enough to kill rank 1 in the middle.
  std::string config = kTinyPlanner;
  config.replace(config.find("env_steps: 240"), 14, "env_steps: 1200");
  write("tiny.yaml", config);
  const std::string args = planner_args() + " --out " + path("k.bin");
  const std::string command = launcher(2) + AOS_TRAIN_PLANNER_BINARY + " " + args + " >" + path("stdout") + " 2>" +
                              path("stderr") + "; echo $? >" + path("code");
  std::thread job([&] { std::system(command.c_str()); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  pid_t victim = -1;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(dir / "k.bin.ckpt") && (victim = rank_pid(AOS_TRAIN_PLANNER_BINARY, 1)) > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(victim, 0) << "no checkpoint or no rank 1 within 120 s: " << slurp(dir / "stderr");
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const auto killed_at = std::chrono::steady_clock::now();
  job.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  EXPECT_LT(seconds, 60.0) << "the job hung after its rank died";
  const int code = std::stoi(slurp(dir / "code"));
  EXPECT_NE(code, 0);
  EXPECT_NE(code, 124) << "ended by the test's timeout, not by the launcher";
  const std::string err = slurp(dir / "stderr");
  EXPECT_NE(err.find("rank 1"), std::string::npos) << err;  // the launcher names the rank that died
  EXPECT_NE(err.find("rank 0: stopped by the launcher"), std::string::npos) << err;  // and rank 0 says why it stops
  EXPECT_FALSE(fs::exists(dir / "k.bin"));
  ASSERT_TRUE(fs::exists(dir / "k.bin.ckpt"));
  // The last checkpoint resumes on one process to the bytes of a run never interrupted.
  Outcome o = run(0, AOS_TRAIN_PLANNER_BINARY, args + " --resume");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("resumed from"), std::string::npos) << o.out;
  o = run(0, AOS_TRAIN_PLANNER_BINARY, planner_args() + " --out " + path("whole.bin"));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(dir / "k.bin"), slurp(dir / "whole.bin"));
}

}  // namespace
}  // namespace aos::testing_support
