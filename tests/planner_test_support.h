#pragma once
// Helpers the planner tests share: a scratch folder per test process and the message of
// the InputError a call must throw.
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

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

}  // namespace aos::testing_support
