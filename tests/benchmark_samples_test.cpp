// Benchmark generation: config parsing and its errors, counts, disjoint rooms, determinism
// whatever the thread count, and every sample re-creatable with a replayable oracle.
#include <dlfcn.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include <gtest/gtest.h>

#include "src/benchmark/sample.h"
#include "src/common/error.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

namespace aos::benchmark {
namespace {

std::string config_error(const std::string& yaml) {
  try {
    parse_benchmark_config(yaml, "bench.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(BenchmarkConfig, DefaultsArePaperSplitsAndTheShippedFileMatches) {
  const BenchmarkConfig defaults;
  int total = 0;
  for (const auto& s : defaults.splits) total += s.samples;
  EXPECT_EQ(total, 5845);
  const BenchmarkConfig shipped = read_benchmark_config(std::string(AOS_SOURCE_DIR) + "/configs/benchmark.yaml");
  EXPECT_EQ(shipped.canonical(), defaults.canonical());
  EXPECT_EQ(hash_hex("abc"), "e71fa2190541574b");  // FNV-1a 64
}

TEST(BenchmarkConfig, ErrorsNameTheKey) {
  EXPECT_EQ(config_error("sed: 3\n"), "bench.yaml: key 'sed': unknown key");
  EXPECT_EQ(config_error("oracle: {min_range: 1}\n"), "bench.yaml: key 'oracle.min_range': unknown key");
  EXPECT_EQ(config_error("splits: {train: {rooms: [1, 20], samples: x}}\n"),
            "bench.yaml: key 'splits.train.samples': expected a integer");
  EXPECT_EQ(config_error("splits: {train: {rooms: [1, 20]}, val: {rooms: [20, 25]}}\n"),
            "bench.yaml: key 'splits.val': room 20 is in two splits");
  EXPECT_EQ(config_error("splits: {test: {rooms: [26, 31]}}\n"),
            "bench.yaml: key 'splits.test': rooms must satisfy 1 <= first <= last <= 30, got [26, 31]");
  EXPECT_EQ(config_error("seed: [1\n").rfind("bench.yaml:", 0), 0u);
  // Found by tests/fuzz/fuzz_configs: a key that is a list threw yaml-cpp's own exception.
  EXPECT_EQ(config_error("oracle: {[1, 2]: 3}\n"), "bench.yaml: key 'oracle': a key that is not a name (a list or a mapping)");
  EXPECT_EQ(config_error("? {a: 1}\n: 2\n"), "bench.yaml: key '': a key that is not a name (a list or a mapping)");
}

// World 2's config: the shipped file is world 1's keys plus world 2's, world 1's hash is
// unchanged by the new fields, and the manifest carries the world and its options.
TEST(BenchmarkConfig, WorldTwoIsReadCheckedAndRecordedInTheManifest) {
  const BenchmarkConfig w1 = read_benchmark_config(std::string(AOS_SOURCE_DIR) + "/configs/benchmark.yaml");
  const BenchmarkConfig w2 = read_benchmark_config(std::string(AOS_SOURCE_DIR) + "/configs/benchmark_world2.yaml");
  EXPECT_EQ(w1.world.world, 1);
  EXPECT_EQ(w1.canonical().find("world"), std::string::npos);
  EXPECT_EQ(w2.world.world, 2);
  EXPECT_EQ(w2.seed, w1.seed);
  EXPECT_EQ(w2.canonical().substr(0, w1.canonical().size()), w1.canonical());  // the same splits and rest
  EXPECT_NE(hash_hex(w2.canonical()), hash_hex(w1.canonical()));
  EXPECT_EQ(w2.world.clutter.distractors_min, 20);
  EXPECT_EQ(w2.world.sensor.noise_multiplier, 1.0);
  EXPECT_EQ(config_error("world: 3\n"), "bench.yaml: key 'world': must be 1 or 2, got 3");
  EXPECT_EQ(config_error("world2: {sensor: {noise_multiplier: 0.5}}\n"), "bench.yaml: key 'world2': only with world: 2");
  EXPECT_EQ(config_error("world: 2\nworld2: {sensor: {noise: 1}}\n"), "bench.yaml: key 'world2.sensor.noise': unknown key");
  EXPECT_EQ(config_error("world: 2\nworld2: {sensor: {noise_multiplier: -1}}\n"),
            "bench.yaml: key 'world2.sensor.noise_multiplier': must be >= 0");
  EXPECT_EQ(config_error("world: 2\nworld2: {actuation_noise: 2}\n"), "bench.yaml: key 'world2.actuation_noise': must be in [0, 1]");
  const BenchmarkConfig half = parse_benchmark_config("world2: {actuation_noise: 0.5, clutter: {distractors_max: 40}}\nworld: 2\n", "b.yaml");
  EXPECT_EQ(half.world.actuation.multiplier, 0.5);
  EXPECT_EQ(half.world.clutter.distractors_max, 40);
  // The manifest: world 1's has no world key; world 2's round-trips every option.
  EXPECT_EQ(manifest_json(w1, {}).find("world"), std::string::npos);
  const Manifest m = parse_manifest(manifest_json(half, {}), "manifest.json");
  EXPECT_EQ(m.world.world, 2);
  EXPECT_EQ(m.world.canonical(), half.world.canonical());
  std::string broken = manifest_json(half, {});
  broken.replace(broken.find("\"distractors_max\""), 17, "\"distractors_mux\"");
  try {
    parse_manifest(broken, "manifest.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "manifest.json: field 'world2.clutter.distractors_max': missing or not a number");
  }
  // read_samples gives every sample the manifest's world.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "aos_world2_manifest_test";
  std::filesystem::create_directories(dir);
  Sample s = make_sample(half, half.splits[1], 0);
  EXPECT_EQ(s.world.world, 2);
  {
    std::ofstream(dir / "samples.jsonl") << sample_json_line(s) << "\n";
    std::ofstream(dir / "manifest.json") << manifest_json(half, {s});
  }
  const std::vector<Sample> read = read_samples(dir / "samples.jsonl");
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].world.canonical(), half.world.canonical());
  EXPECT_EQ(read[0].scene_spec().world.world, 2);
  std::filesystem::remove_all(dir);
}

TEST(BenchmarkSamples, SubsetIsDeterministicWhateverTheThreadCount) {
  const BenchmarkConfig config;
  GenerationOptions one, two;
  one.limit_per_split = two.limit_per_split = 8;
  one.threads = 1;
  two.threads = 2;
  const auto a = generate_samples(config, one);
  const auto b = generate_samples(config, two);
  ASSERT_EQ(a.size(), 24u);
  ASSERT_EQ(b.size(), 24u);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(sample_json_line(a[i]), sample_json_line(b[i]));
  EXPECT_EQ(manifest_json(config, a), manifest_json(config, b));
}

// The library file that defines a BLAS/LAPACK symbol for this process.
std::string defining_file(const char* symbol) {
  void* address = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) return "";
  return std::filesystem::weakly_canonical(info.dli_fname).string();
}

TEST(BenchmarkSamples, IpoptRunsOnTheReferenceBlasAndLapack) {
  // ATLAS's dpotrf rounds differently with the heap layout (solvers/CMakeLists.txt).
  for (const char* symbol : {"dpotrf_", "dpotrs_"}) {
    EXPECT_EQ(defining_file(symbol).rfind(AOS_REFERENCE_LAPACK_DIR, 0), 0u) << symbol;
  }
  for (const char* symbol : {"dgemm_", "dtrsm_", "ddot_", "dnrm2_"}) {
    EXPECT_EQ(defining_file(symbol).rfind(AOS_REFERENCE_BLAS_DIR, 0), 0u) << symbol;
  }
}

TEST(BenchmarkSamples, SameSampleWhateverTheHeapLayout) {
  // train-02001 came out with pitch_deg ...534 or ...52 from run to run with ATLAS:
  // allocations between repetitions move Ipopt's arrays.
  const BenchmarkConfig config;
  const SplitConfig& train = config.splits[0];
  ASSERT_EQ(train.name, "train");
  const std::string first = sample_json_line(make_sample(config, train, 2001));
  std::vector<std::unique_ptr<char[]>> ballast;
  for (const int salt : {3, 11}) {
    for (int rep = 1; rep < 5; ++rep) {
      for (int k = 0; k < rep * salt + 1; ++k) {
        ballast.push_back(std::make_unique<char[]>(8 * (k % 13 + 1) + rep));
      }
      ASSERT_EQ(sample_json_line(make_sample(config, train, 2001)), first)
          << "salt " << salt << " repetition " << rep;
    }
  }
}

TEST(BenchmarkSamples, CountsRoomsAndRecreatableSamples) {
  const BenchmarkConfig config;
  GenerationOptions options;
  options.limit_per_split = 30;
  const auto samples = generate_samples(config, options);
  std::map<std::string, std::set<int>> rooms;
  std::map<std::string, int> counts;
  for (const Sample& s : samples) {
    rooms[s.split].insert(s.room);
    ++counts[s.split];
  }
  EXPECT_EQ(counts["train"], 30);
  EXPECT_EQ(counts["val"], 30);
  EXPECT_EQ(counts["test"], 30);
  for (int r : rooms["train"]) EXPECT_TRUE(r >= 1 && r <= 20);
  for (int r : rooms["val"]) EXPECT_TRUE(r >= 21 && r <= 25);
  for (int r : rooms["test"]) EXPECT_TRUE(r >= 26 && r <= 30);
  EXPECT_EQ(rooms["val"].size(), 5u);
  for (const Sample& s : samples) {
    // Re-create the scene and the start pose from the sample alone.
    const sim::Scene scene = sim::generate_scene(sim::SceneSpec{s.room, s.seed, s.target});
    const sim::SceneObject& target = scene.object(scene.target_instance);
    EXPECT_TRUE(target.box.center.isApprox(s.target_box.center, 1e-12)) << s.id;
    const geometry::FreeSpace space(scene.room);
    ASSERT_TRUE(space.is_free({s.start.x, s.start.z})) << s.id;
    if (s.split != "train") {
      EXPECT_LE(s.oracle_length, 30) << s.id;
    }
    EXPECT_TRUE(s.difficulty == "easy" || s.difficulty == "moderate" || s.difficulty == "hard");
    // Replaying the oracle's actions meets the oracle's criterion.
    sim::AgentPose pose = s.start;
    for (const sim::Action a : s.oracle_actions) {
      const sim::ActionOutcome out = sim::apply_action(pose, a, space);
      ASSERT_TRUE(out.success) << s.id;
      pose = out.pose;
    }
    sim::TargetViewOptions view_options;
    view_options.samples = config.visibility_samples;
    const sim::TargetViews views(scene, geometry::PinholeCamera{}, view_options);
    const double fraction = views.visible_fraction(pose);
    EXPECT_GE(fraction, config.oracle.min_visible_fraction) << s.id;
  }
}

TEST(BenchmarkSamples, RoundTripAndErrors) {
  const BenchmarkConfig config;
  const Sample s = make_sample(config, config.splits[1], 3);
  const std::string line = sample_json_line(s);
  const auto back = parse_samples(line + "\n", "samples.jsonl");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(sample_json_line(back[0]), line);
  auto error_of = [](const std::string& text) {
    try {
      parse_samples(text, "samples.jsonl");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(error_of("\n[1, 2\n"), "samples.jsonl:2: not valid JSON");
  std::string bad = line;
  bad.replace(bad.find("\"target\":\""), 10, "\"target\":\"Sofa");
  EXPECT_EQ(error_of(bad).rfind("samples.jsonl:1: unknown target 'Sofa", 0), 0u);
  // Found by tests/fuzz/fuzz_samples: a float where an integer belongs was converted with
  // undefined behaviour (6.5e20 to a uint64).
  std::string big_seed = line;
  const size_t at = big_seed.find("\"seed\":") + 7;
  big_seed.replace(at, big_seed.find(',', at) - at, "6.5e20");
  EXPECT_EQ(error_of(big_seed), "samples.jsonl:1: field 'seed': not an integer");
  std::string big_room = line;
  const size_t r = big_room.find("\"room\":") + 7;
  big_room.replace(r, big_room.find(',', r) - r, "4294967297");
  EXPECT_EQ(error_of(big_room), "samples.jsonl:1: field 'room': 4294967297 is out of range");
}

}  // namespace
}  // namespace aos::benchmark
