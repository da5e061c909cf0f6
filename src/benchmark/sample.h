#pragma once
// Benchmark samples and their generation (docs/benchmark.md; formats in docs/formats.md).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "geometry/oriented_box.h"
#include "src/benchmark/benchmark_config.h"
#include "src/sim/agent.h"
#include "src/sim/scene.h"
#include "src/sim/target_view.h"

namespace aos {
class ItemJournal;  // src/common/item_journal.h
}  // namespace aos

namespace aos::benchmark {

struct Sample {
  std::string id;       ///< "<split>-<index, 5 digits>".
  std::string split;    ///< train, val, test.
  int room = 1;
  sim::Category target = sim::Category::kBox;
  std::uint64_t seed = 0;
  sim::AgentPose start;
  std::string difficulty;  ///< easy, moderate, hard.
  int oracle_length = 0;
  std::vector<sim::Action> oracle_actions;
  geometry::OrientedBox target_box;
  double target_yaw = 0.0;
  /// The best viewpoint found of the target (continuous yaw and pitch), its exact visible
  /// fraction, and where it came from: "ipopt" (the optimiser, checked exactly) or
  /// "ring" (the fallback candidate search when no optimiser solution passed the checks).
  struct Viewpoint {
    double x = 0, z = 0, yaw_deg = 0, pitch_deg = 0;
    double visible_fraction = 0.0;
    std::string source = "ipopt";
  } viewpoint;
  double start_visible_fraction = 0.0;
  /// The benchmark's world (its manifest's; not a field of the sample's JSON line).
  sim::WorldOptions world;

  /// The scene the sample is made in.
  sim::SceneSpec scene_spec() const { return {room, seed, target, world}; }
};

std::string sample_json_line(const Sample& s);
/// @throws InputError "FILE:LINE: problem".
std::vector<Sample> parse_samples(const std::string& text, const std::string& source);
/// Reads samples.jsonl; the world of every sample is that of the manifest.json beside it
/// (world 1 without one).
std::vector<Sample> read_samples(const std::filesystem::path& path);

/// The visibility options of a config's exact target views.
sim::TargetViewOptions target_view_options(const BenchmarkConfig& config);

/// The oracle's goal set of a scene: the checked Ipopt viewpoints, then the ring search's
/// candidates (empty when the ring search finds no good view). `best` receives the
/// sample's reported viewpoint.
std::vector<Eigen::Vector2d> goal_viewpoints(const BenchmarkConfig& config, const sim::Scene& scene,
                                             const geometry::FreeSpace& free_space, const sim::TargetViews& views,
                                             Sample::Viewpoint* best = nullptr);

/// Builds one sample (index `index` of split `split`): deterministic in (config, split,
/// index) alone, so the result does not depend on threads or order.
/// @throws std::runtime_error if no solvable sample was found within the attempts.
Sample make_sample(const BenchmarkConfig& config, const SplitConfig& split, int index);

struct GenerationOptions {
  int limit_per_split = -1;  ///< < 0: the configured counts.
  int threads = 2;
  /// This process's share of a job of `shards` processes (docs/scaling.md): the samples
  /// whose position k in the full list has k % shards == shard.
  int shard = 0, shards = 1;
  /// Called from the calling thread about twice a second: (done, total) of this share.
  std::function<void(int, int)> progress;
  /// The run's checkpoint (one process only; nullptr: none): each sample's JSON line as it
  /// is made, under its position in the full list; the samples it holds are read, not made
  /// again (each is a pure function of its index), and a SIGTERM ends the run with
  /// StopRequested once the samples in progress are journaled.
  ItemJournal* journal = nullptr;
};

/// What a benchmark's journal is made with: the config and the limit.
std::string benchmark_journal_key(const BenchmarkConfig& config, const GenerationOptions& options);

/// All samples, split by split in index order (with shards > 1: this shard's, in order).
std::vector<Sample> generate_samples(const BenchmarkConfig& config, const GenerationOptions& options);
/// How many samples generate_samples makes in all shards together.
int generated_sample_count(const BenchmarkConfig& config, const GenerationOptions& options);

/// manifest.json: counts per split, category and difficulty, config hash, format version.
std::string manifest_json(const BenchmarkConfig& config, const std::vector<Sample>& samples);

/// What a reader needs of manifest.json (the rest is for people).
struct Manifest {
  int format_version = 0;
  std::string config_hash;  ///< hash_hex of the generating config's canonical text.
  std::int64_t samples = 0;
  sim::WorldOptions world;  ///< "world" (1 when absent) and, for world 2, "world2".
};
/// @throws InputError "SOURCE: field 'x': problem" (or "SOURCE: not valid JSON").
Manifest parse_manifest(const std::string& text, const std::string& source);

/// Checks that the benchmark folder `dir` was made with `config` (read from
/// `config_path`), as the A* expert of an imitation needs: its manifest's config hash.
/// @throws InputError naming the manifest's field, both hashes and the config file.
void check_made_with(const std::filesystem::path& dir, const BenchmarkConfig& config, const std::string& config_path);

}  // namespace aos::benchmark
