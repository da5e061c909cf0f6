#pragma once
// A small, fixed pseudo-random generator (SplitMix64). AOS uses it instead of the standard
// library's distributions, whose output may differ between implementations: the same seed
// gives the same numbers on every platform.

#include <cstdint>

namespace aos {

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n), n > 0.
  int index(int n) { return static_cast<int>(uniform() * n); }
  /// The generator's state: Random(state()) continues the same sequence (checkpoints).
  std::uint64_t state() const { return state_; }
  /// True with probability p.
  bool chance(double p) { return uniform() < p; }

 private:
  std::uint64_t state_;
};

/// Mixes values into one seed (for per-room / per-sample / per-purpose streams).
inline std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) {
  Random r(a * 0x9e3779b97f4a7c15ULL ^ (b + 0x632be59bd9b4e019ULL));
  return r.next();
}

}  // namespace aos
