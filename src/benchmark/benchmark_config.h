#pragma once
// The benchmark's definition (configs/benchmark.yaml; docs/benchmark.md). Defaults are the
// paper's split sizes; every field maps onto one YAML key and unknown keys are an error.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "solvers/viewpoint_optimizer.h"
#include "src/benchmark/oracle.h"
#include "src/sim/world.h"

namespace aos::benchmark {

struct SplitConfig {
  std::string name;
  int first_room = 1, last_room = 20;  ///< Inclusive.
  int samples = 0;
  bool fixed_start = true;        ///< val/test: evaluated from the stored start pose.
  int max_oracle_length = 30;     ///< Samples must be solvable within this many actions.
};

struct DifficultyConfig {
  int easy_max_oracle_length = 4;        ///< ...and the target within or near the view:
  double easy_near_view_deg = 67.5;      ///< direction within this of the optical axis.
  int moderate_max_oracle_length = 12;   ///< Longer is hard.
};

struct BenchmarkConfig {
  int format_version = 1;
  std::uint64_t seed = 20211020;
  std::vector<SplitConfig> splits = {
      {"train", 1, 20, 3991, false, 60},
      {"val", 21, 25, 966, true, 30},
      {"test", 26, 30, 888, true, 30},
  };
  OracleOptions oracle;
  solvers::ViewpointOptions optimizer = {1, 15, 1e-5};  ///< starts, max_iterations, tolerance
  DifficultyConfig difficulty;
  int visibility_samples = 128;    ///< Surface samples for exact visibility.
  int max_start_attempts = 12;     ///< Start poses tried per scene before a new scene seed.
  int max_scene_attempts = 8;      ///< Scene seeds tried per sample.
  /// The world the scenes are made in (`world: 2` and the `world2:` section;
  /// docs/simulator.md, "World 2"). World 1's canonical text, hence hash, has no world line.
  sim::WorldOptions world;

  /// A canonical text of every field (what the manifest's config hash covers).
  std::string canonical() const;
};

/// Reads a YAML config. @throws InputError "FILE: key 'a.b': problem" for unknown keys,
/// wrong types, impossible values (empty or overlapping room ranges, rooms outside 1..30).
BenchmarkConfig read_benchmark_config(const std::filesystem::path& path);
BenchmarkConfig parse_benchmark_config(const std::string& yaml, const std::string& source);

/// FNV-1a 64 of a text, as 16 hex digits.
std::string hash_hex(const std::string& text);

}  // namespace aos::benchmark
