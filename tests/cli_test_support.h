#pragma once
// Shared by the CLI tests: run a tool with stdout and stderr captured, in a scratch folder
// per test.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace aos::testing_support {

namespace fs = std::filesystem;

struct Outcome {
  int code;
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs "command" with stdout and stderr redirected to files in `dir`.
inline Outcome run_captured(const std::string& command, const fs::path& dir) {
  const std::string cmd = command + " >" + (dir / "stdout").string() + " 2>" + (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "stdout"), slurp(dir / "stderr")};
}

/// A test fixture with a fresh scratch folder and a binary to run.
class CliTest : public ::testing::Test {
 protected:
  explicit CliTest(std::string binary) : binary_(std::move(binary)) {}
  fs::path dir = fs::temp_directory_path() / ("aos_cli_" + std::to_string(::getpid()) + "_" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; }
  Outcome run(const std::string& args) { return run_captured(binary_ + " " + args, dir); }

 private:
  std::string binary_;
};

}  // namespace aos::testing_support
