// aos_sim: render a walk through one procedural living room, or measure the simulator's
// speed. See README "aos_sim" and docs/formats.md.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/sim/env.h"
#include "src/sim/image_io.h"
#include "src/sim/target_view.h"
#include "src/benchmark/sample.h"

namespace {

using aos::InputError;
using namespace aos::sim;

struct Flags {
  int room = 1;
  std::uint64_t seed = 0;
  std::string target = "Box", start, actions, out, benchmark, sample;
  int width = 300, height = 300;
  bool bench = false;
  int steps = 20000;
  int world = 1;
  double noise_multiplier = 1.0, actuation_noise = 0.0;
};

// The world of --world (or the benchmark's), with the noise flags applied.
WorldOptions world_of(const Flags& flags) {
  WorldOptions w = world_defaults(flags.world);
  if (flags.world == 1) return w;
  if (!(flags.noise_multiplier >= 0)) throw InputError("--noise-multiplier: must be >= 0");
  if (!(flags.actuation_noise >= 0 && flags.actuation_noise <= 1)) throw InputError("--actuation-noise: must be in [0, 1]");
  w.sensor.noise_multiplier = flags.noise_multiplier;
  w.actuation.multiplier = flags.actuation_noise;
  return w;
}

EnvOptions env_options(const Flags& flags) {
  if (flags.width < 8 || flags.height < 8 || flags.width > 4096 || flags.height > 4096) {
    throw InputError("--width/--height must be in 8..4096, got " + std::to_string(flags.width) + "x" +
                     std::to_string(flags.height));
  }
  EnvOptions options;
  options.camera.width = flags.width;
  options.camera.height = flags.height;
  return options;
}

void write_step(const std::filesystem::path& dir, int step, const Observation& o, const Env& env) {
  char name[32];
  std::snprintf(name, sizeof name, "%03d.png", step);
  const auto rgb = encode_rgb_png(o.rgb, o.width, o.height);
  const auto depth = encode_depth_png(o.depth, o.width, o.height);
  const auto seg = encode_instance_png(EnvGroundTruth::instance_image(env), o.width, o.height);
  auto as_view = [](const std::vector<std::uint8_t>& b) {
    return std::string_view(reinterpret_cast<const char*>(b.data()), b.size());
  };
  aos::write_file_atomically(dir / (std::string("rgb_") + name), as_view(rgb));
  aos::write_file_atomically(dir / (std::string("depth_") + name), as_view(depth));
  aos::write_file_atomically(dir / (std::string("seg_") + name), as_view(seg));
}

// --benchmark DIR --sample ID: the sample's room, seed, target and start pose; with
// --actions oracle, its oracle actions.
Flags from_sample(Flags flags) {
  if (flags.sample.empty()) throw InputError("--benchmark needs --sample ID");
  const auto samples = aos::benchmark::read_samples(std::filesystem::path(flags.benchmark) / "samples.jsonl");
  for (const auto& s : samples) {
    if (s.id != flags.sample) continue;
    flags.room = s.room;
    flags.seed = s.seed;
    flags.target = std::string(category_name(s.target));
    char start[128];
    std::snprintf(start, sizeof start, "%.17g,%.17g,%.17g,%d", s.start.x, s.start.z, s.start.yaw_deg,
                  s.start.horizon_deg);
    flags.start = start;
    flags.world = s.world.world;
    flags.noise_multiplier = s.world.sensor.noise_multiplier;
    flags.actuation_noise = s.world.actuation.multiplier;
    if (flags.actions == "oracle") {
      flags.actions.clear();
      for (size_t i = 0; i < s.oracle_actions.size(); ++i) {
        flags.actions += (i ? "," : "") + std::string(action_name(s.oracle_actions[i]));
      }
    }
    return flags;
  }
  throw InputError("--sample: no sample '" + flags.sample + "' in " + flags.benchmark + "/samples.jsonl");
}

int run_walk(Flags flags) {
  if (flags.out.empty()) throw InputError("--out DIR is required (or use --bench)");
  if (!flags.benchmark.empty()) flags = from_sample(flags);
  const auto target = target_category(flags.target);
  if (!target) {
    throw InputError("--target: unknown category '" + flags.target +
                     "' (Box, Newspaper, GarbageCan, WateringCan, HousePlant, Statue)");
  }
  if (flags.room < 1 || flags.room > kRoomCount) {
    throw InputError("--room: must be in 1..30, got " + std::to_string(flags.room));
  }
  const std::vector<Action> actions = parse_action_list(flags.actions, "--actions");
  const EnvOptions options = env_options(flags);
  auto built = std::make_shared<const Scene>(generate_scene(SceneSpec{flags.room, flags.seed, *target, world_of(flags)}));
  std::optional<AgentPose> start;
  if (flags.start == "target") {
    // Inspection aid (uses ground truth): start at the best free view of the target.
    const aos::geometry::FreeSpace space(built->room, options.agent.body);
    const auto best = TargetViews(*built, options.camera).best_view(space);
    if (!best) throw InputError("--start target: no free pose sees the target");
    start = best->pose;
  } else if (!flags.start.empty()) {
    start = parse_pose_text(flags.start, "--start");
  }
  Env env(options);
  Observation o = env.reset(built, start);
  const std::filesystem::path dir(flags.out);
  aos::create_output_folder(dir);
  const double camera_height = env.options().agent.camera_height_m;
  std::vector<AgentPose> path = {o.pose};
  std::string poses = pose_json_line(0, "Start", o.pose, camera_height, false, false) + "\n";
  write_step(dir, 0, o, env);
  for (size_t i = 0; i < actions.size(); ++i) {
    const StepResult r = env.step(actions[i]);
    const int step = static_cast<int>(i) + 1;
    write_step(dir, step, r.observation, env);
    path.push_back(r.pose);
    poses += pose_json_line(step, std::string(action_name(actions[i])), r.pose, camera_height, r.collided, r.failed) + "\n";
  }
  const Scene& scene = EnvGroundTruth::scene(env);
  const auto topdown = encode_topdown_png(scene, path, env.options().camera.hfov_deg);
  aos::write_file_atomically(dir / "topdown.png",
                             std::string_view(reinterpret_cast<const char*>(topdown.data()), topdown.size()));
  aos::write_file_atomically(dir / "scene.json", scene_json(scene));
  aos::write_file_atomically(dir / "poses.jsonl", poses);
  std::printf("world %d room %d seed %llu target %s: %zu steps, %zu objects, %zu triangles\n", flags.world, flags.room,
              static_cast<unsigned long long>(flags.seed), flags.target.c_str(), actions.size() + 1,
              scene.objects.size(), scene.mesh.triangles.size());
  std::printf("wrote %s/{rgb,depth,seg}_000..%03zu.png, topdown.png, scene.json, poses.jsonl\n",
              dir.string().c_str(), actions.size());
  return 0;
}

struct BenchResult {
  long steps = 0, collisions = 0;
  double seconds = 0.0, scene_ms = 0.0;
};

BenchResult bench_world(const Flags& flags, const WorldOptions& world) {
  const EnvOptions options = env_options(flags);
  std::vector<std::shared_ptr<const Scene>> scenes;
  const auto& targets = target_categories();
  BenchResult r;
  for (int room = 1; room <= kRoomCount; ++room) {
    const auto t0 = std::chrono::steady_clock::now();
    scenes.push_back(std::make_shared<const Scene>(generate_scene(SceneSpec{room, 0, targets[room % 6], world})));
    r.scene_ms += 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRoomCount;
  }
  Env env(options);
  aos::Random rng(7);
  const int per_room = flags.steps / kRoomCount;
  for (const auto& scene : scenes) {
    env.reset(scene);  // renderer set-up is per scene, not per step: outside the timing
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < per_room; ++i) {
      r.collisions += env.step(static_cast<Action>(rng.index(kActionCount))).collided;
    }
    r.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.steps += per_room;
  }
  return r;
}

// World 1 alone; with --world 2, world 1 then world 2 in one run (the last line is world 2's).
int run_bench(const Flags& flags) {
  if (flags.steps < 30) throw InputError("--steps must be >= 30, got " + std::to_string(flags.steps));
  std::printf("resolution: %dx%d\nrooms: %d\n", flags.width, flags.height, kRoomCount);
  std::vector<int> worlds = {1};
  if (flags.world == 2) worlds.push_back(2);
  for (const int w : worlds) {
    Flags f = flags;
    f.world = w;
    const BenchResult r = bench_world(f, world_of(f));
    const std::string prefix = flags.world == 1 ? "" : "world" + std::to_string(w) + "_";
    std::printf("%ssteps: %ld\n%scollisions: %ld\n%sseconds: %.3f\n%sscene_ms: %.2f\n", prefix.c_str(), r.steps,
                prefix.c_str(), r.collisions, prefix.c_str(), r.seconds, prefix.c_str(), r.scene_ms);
    if (w != worlds.back()) std::printf("%ssteps_per_second: %.0f\n", prefix.c_str(), r.steps / r.seconds);
    else std::printf("steps_per_second: %.0f\n", r.steps / r.seconds);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"aos_sim: render a walk through a procedural living room (--out), or measure speed (--bench)."};
  Flags flags;
  app.add_option("--room", flags.room, "Room number, 1..30");
  app.add_option("--seed", flags.seed, "Sample seed: appearance, layout, positions");
  app.add_option("--target", flags.target, "Box, Newspaper, GarbageCan, WateringCan, HousePlant or Statue");
  app.add_option("--start", flags.start, "\"x,z,yaw_deg,horizon_deg\", or \"target\" for the best view of the target; default: derived from the seed");
  app.add_option("--actions", flags.actions, "Comma-separated actions, e.g. MoveAhead,RotateLeft,LookDown");
  app.add_option("--width", flags.width, "Image width in pixels (default 300)");
  app.add_option("--height", flags.height, "Image height in pixels (default 300)");
  app.add_option("--out", flags.out, "Output folder");
  app.add_option("--benchmark", flags.benchmark, "Benchmark folder: re-create --sample ID's scene and start pose");
  app.add_option("--sample", flags.sample, "Sample id (with --benchmark); --actions oracle replays its oracle");
  app.add_flag("--bench", flags.bench, "Random actions across all 30 rooms; last line steps_per_second: X");
  app.add_option("--steps", flags.steps, "Steps for --bench (default 20000)");
  app.add_option("--world", flags.world, "World 1 (default) or 2 (light, shadows, noise, clutter); with --bench 2, both")
      ->check(CLI::IsMember({1, 2}));
  app.add_option("--noise-multiplier", flags.noise_multiplier, "World 2: sensor noise scale (default 1; 0: clean)");
  app.add_option("--actuation-noise", flags.actuation_noise, "World 2: actuation noise scale, 0..1 (default 0)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    return flags.bench ? run_bench(flags) : run_walk(flags);
  } catch (const InputError& e) {
    std::cerr << "aos_sim: " << e.what() << "\n";
    return 2;
  }
}
