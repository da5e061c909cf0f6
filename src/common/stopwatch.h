#pragma once
// Wall time since a steady-clock instant, in seconds: the progress lines and profiles.

#include <chrono>

namespace aos {

inline double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace aos
