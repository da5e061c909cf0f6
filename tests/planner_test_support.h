#pragma once
// Helpers the planner tests share: a scratch folder per test process, the message of
// the InputError a call must throw, and a small train set of every category.
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/error.h"

namespace aos::testing_support {

/// `name` in a folder of this process's own under the temp directory (made if needed).
inline std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("aos_planner_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

/// What f() throws as InputError; a test failure (and "") when it throws nothing.
inline std::string expect_input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

/// Train samples of every category in two rooms each (the split holds each category's
/// samples in runs of 20, one a room): 12 samples, made once per test binary.
inline const std::vector<benchmark::Sample>& every_category_train_samples() {
  static const std::vector<benchmark::Sample> samples = [] {
    const benchmark::BenchmarkConfig config;
    std::vector<benchmark::Sample> out;
    for (int c = 0; c < 6; ++c) {
      for (int j = 0; j < 2; ++j) out.push_back(benchmark::make_sample(config, config.splits[0], 20 * c + j));
    }
    return out;
  }();
  return samples;
}

}  // namespace aos::testing_support
