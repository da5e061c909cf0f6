// Faults a long run meets, on the real tools (docs/reliability.md, "Faults"):
//  - kill -9 at spread-out moments of aos_iou --out, aos_make_benchmark and aos_eval: an
//    output is either absent or complete under its final name, and a rerun gives the
//    bytes of an uninterrupted run;
//  - an output folder that is missing, read-only or on a full disk (a file-size limit):
//    one line naming the path, exit 2, and no file left behind.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <thread>
#include <vector>

#include "tests/cli_test_support.h"

namespace aos::testing_support {
namespace {

using Clock = std::chrono::steady_clock;

/// Starts `command` (through /bin/sh, which execs it, so the pid is the tool's own) with
/// stdout and stderr in `dir`; `setup` runs in the child just before.
pid_t spawn(const std::string& command, const fs::path& dir, const std::function<void()>& setup = {}) {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1), ::dup2(e, 2);
    if (setup) setup();
    std::string line = "exec ";
    line += command;
    ::execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

Outcome wait_for(pid_t pid, const fs::path& dir) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "stdout"), slurp(dir / "stderr")};
}

/// Files in `folder` whose name starts with `prefix` (outputs and their temporaries).
std::vector<std::string> files_starting(const fs::path& folder, const std::string& prefix) {
  std::vector<std::string> names;
  if (!fs::exists(folder)) return names;
  for (const auto& e : fs::directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0) names.push_back(name);
  }
  return names;
}

class Faults : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() /
                 ("aos_faults_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override {
    std::error_code ignored;
    fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ignored);
    fs::remove_all(dir, ignored);
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; }

  /// Runs `command` once to the end (the reference bytes of `outputs`), then `trials`
  /// times killed with SIGKILL at moments spread over the reference run's duration. After
  /// every kill each output is absent or byte-identical to the reference; at least half
  /// the kills must land while the tool still runs. Then one more run must give the
  /// reference bytes. `clean` removes the outputs between runs.
  void kill_at_spread_moments(const std::string& command, const std::vector<fs::path>& outputs, int trials,
                              const std::function<void()>& clean) {
    clean();
    const auto t0 = Clock::now();
    const Outcome reference_run = wait_for(spawn(command, dir), dir);
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    ASSERT_EQ(reference_run.code, 0) << reference_run.err;
    std::vector<std::string> reference;
    for (const fs::path& p : outputs) {
      ASSERT_TRUE(fs::exists(p)) << p;
      reference.push_back(slurp(p));
    }
    int killed_mid_run = 0;
    for (int k = 0; k < trials; ++k) {
      clean();
      const pid_t pid = spawn(command, dir);
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds * (k + 0.5) / trials));
      ::kill(pid, SIGKILL);
      int status = 0;
      ::waitpid(pid, &status, 0);
      killed_mid_run += WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
      for (size_t i = 0; i < outputs.size(); ++i) {
        if (fs::exists(outputs[i])) {
          EXPECT_EQ(slurp(outputs[i]), reference[i]) << "partial " << outputs[i];
        }
      }
    }
    EXPECT_GE(killed_mid_run, (trials + 1) / 2) << "the runs ended before the kills (reference " << seconds << " s)";
    clean();
    const Outcome rerun = wait_for(spawn(command, dir), dir);
    ASSERT_EQ(rerun.code, 0) << rerun.err;
    for (size_t i = 0; i < outputs.size(); ++i) EXPECT_EQ(slurp(outputs[i]), reference[i]) << outputs[i];
  }

  /// A box-pair CSV of `n` overlapping random pairs (the exact IoU of 20,000 takes about a second).
  void write_pairs(const std::string& name, int n) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0), size(0.2, 2.0), yaw(-3.0, 3.0);
    std::string csv = "ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw\n";
    char line[512];
    for (int i = 0; i < n; ++i) {
      const double x = u(rng), y = u(rng), z = u(rng);
      std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", x, y,
                    z, size(rng), size(rng), size(rng), yaw(rng), x + 0.5 * u(rng), y + 0.5 * u(rng),
                    z + 0.5 * u(rng), size(rng), size(rng), size(rng), yaw(rng));
      csv += line;
    }
    write(name, csv);
  }

  /// A benchmark small enough for seconds: 12 train, 4 val, 4 test samples.
  void write_tiny_benchmark_config(const std::string& name) {
    write(name,
          "splits:\n  train: {rooms: [1, 2], samples: 12, fixed_start: false, max_oracle_length: 60}\n"
          "  val: {rooms: [21, 25], samples: 4}\n  test: {rooms: [26, 30], samples: 4}\n");
  }
};

TEST_F(Faults, KilledIouRunLeavesNoPartialOutput) {
  write_pairs("pairs.csv", 20000);
  const fs::path out = dir / "out.csv";
  kill_at_spread_moments(std::string(AOS_IOU_BINARY) + " --pairs " + path("pairs.csv") + " --method exact --out " +
                             out.string(),
                         {out}, 6, [&] { fs::remove(out); });
}

TEST_F(Faults, KilledBenchmarkGenerationLeavesNoPartialOutput) {
  write_tiny_benchmark_config("bench.yaml");
  const fs::path bench = dir / "bench";
  kill_at_spread_moments(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + path("bench.yaml") + " --out " +
                             bench.string() + " --threads 2",
                         {bench / "samples.jsonl", bench / "manifest.json"}, 4, [&] { fs::remove_all(bench); });
}

TEST_F(Faults, KilledEvaluationLeavesNoPartialOutput) {
  write_tiny_benchmark_config("bench.yaml");
  const Outcome made = run_captured(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + path("bench.yaml") +
                                        " --out " + path("bench"),
                                    dir);
  ASSERT_EQ(made.code, 0) << made.err;
  const fs::path report = dir / "r.json", episodes = dir / "e.jsonl";
  kill_at_spread_moments(std::string(AOS_EVAL_BINARY) + " --benchmark " + path("bench") +
                             " --split train --policy random --detector gt --stop gt --threads 1 --out " +
                             report.string() + " --episodes " + episodes.string(),
                         {report, episodes}, 4, [&] { fs::remove(report), fs::remove(episodes); });
}

// Every tool that writes, pointed at a folder that does not exist (or a file in the way).
TEST_F(Faults, MissingOutputFolderIsOneLineAndExitTwo) {
  write_pairs("pairs.csv", 3);
  write("afile", "x");
  const std::string missing = path("no/such/folder");
  struct Case {
    std::string command, expected_err;
  };
  const std::vector<Case> cases = {
      {std::string(AOS_IOU_BINARY) + " --pairs " + path("pairs.csv") + " --out " + missing + "/out.csv",
       missing + "/out.csv: cannot write: No such file or directory\n"},
      {std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + std::string(AOS_SOURCE_DIR) +
           "/configs/benchmark.yaml --out " + path("afile") + "/bench",
       "aos_make_benchmark: " + path("afile") + "/bench: cannot create folder: Not a directory\n"},
      {std::string(AOS_SIM_BINARY) + " --room 1 --actions MoveAhead --out " + path("afile") + "/walk",
       "aos_sim: " + path("afile") + "/walk: cannot create folder: Not a directory\n"},
  };
  for (const Case& c : cases) {
    const Outcome o = wait_for(spawn(c.command, dir), dir);
    EXPECT_EQ(o.code, 2) << c.command;
    EXPECT_EQ(o.err, c.expected_err);
  }
  EXPECT_FALSE(fs::exists(dir / "no"));
}

// A read-only folder. Root ignores permission bits, so as root the tool runs as nobody.
TEST_F(Faults, ReadOnlyOutputFolderIsOneLineAndExitTwo) {
  write_pairs("pairs.csv", 3);
  fs::create_directories(dir / "ro");
  fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                           fs::perms::others_exec);
  fs::permissions(dir / "pairs.csv", fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                                         fs::perms::others_read);
  fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                  fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const bool as_root = ::geteuid() == 0;
  auto drop_root = [as_root] {
    if (as_root && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(126);
  };
  // stdout and stderr go to files the unprivileged child can write.
  const fs::path logs = fs::temp_directory_path() / ("aos_faults_logs_" + std::to_string(::getpid()));
  fs::create_directories(logs);
  fs::permissions(logs, fs::perms::all);
  const std::string out = path("ro") + "/out.csv";
  Outcome o = wait_for(spawn(std::string(AOS_IOU_BINARY) + " --pairs " + path("pairs.csv") + " --out " + out, logs,
                             drop_root),
                       logs);
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, out + ": cannot write: Permission denied\n");
  const std::string bench = path("ro") + "/bench";
  o = wait_for(spawn(std::string(AOS_MAKE_BENCHMARK_BINARY) + " --config " + std::string(AOS_SOURCE_DIR) +
                         "/configs/benchmark.yaml --out " + bench,
                     logs, drop_root),
               logs);
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "aos_make_benchmark: " + bench + ": cannot create folder: Permission denied\n");
  EXPECT_TRUE(files_starting(dir / "ro", "").empty());
  fs::remove_all(logs);
}

// A full disk, as a file-size limit (RLIMIT_FSIZE, with SIGXFSZ ignored so that the write
// fails with EFBIG instead of killing the process): the temporary is removed and the final
// name never appears.
TEST_F(Faults, FullDiskIsOneLineAndExitTwoAndLeavesNothing) {
  write_pairs("pairs.csv", 200);
  auto limit_file_size = [] {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &limit);
  };
  const fs::path logs = dir / "logs";
  fs::create_directories(logs);
  const Outcome o = wait_for(spawn(std::string(AOS_IOU_BINARY) + " --pairs " + path("pairs.csv") + " --out " +
                                       path("out.csv"),
                                   logs, limit_file_size),
                             logs);
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, path("out.csv") + ": cannot write: File too large\n");
  EXPECT_TRUE(files_starting(dir, "out.csv").empty());
}

}  // namespace
}  // namespace aos::testing_support
