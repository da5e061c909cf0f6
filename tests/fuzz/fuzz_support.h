#pragma once
// Shared by the libFuzzer harnesses (docs/reliability.md). Every reader must end in a
// result or in an aos::InputError whose message is one line starting with the name of
// what was read; any other exception, a crash, a sanitizer report or a failed check
// below is a defect, and libFuzzer keeps the input that caused it.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "src/common/error.h"

namespace aos::fuzz {

inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz check failed: %s\n", what);
    std::abort();
  }
}

inline std::string_view as_text(const std::uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Runs `read`; an InputError must be one line that starts with `source`.
template <class Read>
void result_or_input_error(const std::string& source, Read&& read) {
  try {
    read();
  } catch (const InputError& e) {
    const std::string_view message = e.what();
    if (message.rfind(source, 0) != 0 || message.find('\n') != std::string_view::npos) {
      std::fprintf(stderr, "InputError message is not one line starting with '%s': %s\n", source.c_str(), e.what());
      std::abort();
    }
  }
}

}  // namespace aos::fuzz
