// Simulator throughput: `sim_bench` (Release). One step = one random action + a full
// render (RGB, depth, instance ids); all 30 rooms, one thread. items_per_second = steps/s.
// BM_StepWorld/W/300 measures worlds 1 and 2 in one run (world 2: light and sensor noise);
// BM_SensorNoise the noise alone, BM_GenerateSceneWorld2 a scene with its bake.
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "src/common/random.h"
#include "src/sim/env.h"

namespace aos::sim {
namespace {

const std::vector<std::shared_ptr<const Scene>>& all_rooms(int world = 1) {
  static const auto make = [](int w) {
    std::vector<std::shared_ptr<const Scene>> s;
    for (int room = 1; room <= kRoomCount; ++room) {
      s.push_back(std::make_shared<const Scene>(
          generate_scene(SceneSpec{room, 0, target_categories()[room % 6], world_defaults(w)})));
    }
    return s;
  };
  static const auto world1 = make(1), world2 = make(2);
  return world == 1 ? world1 : world2;
}

// One environment per room at size x size, reset to the room's scene.
std::vector<std::unique_ptr<Env>> envs_of_all_rooms(int size, int world = 1) {
  EnvOptions options;
  options.camera.width = options.camera.height = size;
  std::vector<std::unique_ptr<Env>> envs;
  for (const auto& scene : all_rooms(world)) {
    envs.push_back(std::make_unique<Env>(options));
    envs.back()->reset(scene);
  }
  return envs;
}

void BM_Step(benchmark::State& state) {
  const auto envs = envs_of_all_rooms(static_cast<int>(state.range(0)));
  Random rng(3);
  size_t i = 0;
  for (auto _ : state) {
    Env& env = *envs[(i++ / 16) % envs.size()];  // 16 steps per room, then the next room
    benchmark::DoNotOptimize(env.step(static_cast<Action>(rng.index(kActionCount))).observation.depth.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_Step)->Arg(300)->Arg(128)->Unit(benchmark::kMicrosecond);

void BM_StepWorld(benchmark::State& state) {
  const auto envs = envs_of_all_rooms(static_cast<int>(state.range(1)), static_cast<int>(state.range(0)));
  Random rng(3);
  size_t i = 0;
  for (auto _ : state) {
    Env& env = *envs[(i++ / 16) % envs.size()];
    benchmark::DoNotOptimize(env.step(static_cast<Action>(rng.index(kActionCount))).observation.depth.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_StepWorld)->Args({1, 300})->Args({2, 300})->Unit(benchmark::kMicrosecond);

// World 2's sensor noise on a rendered 300 x 300 frame (RGB and depth), alone.
void BM_SensorNoise(benchmark::State& state) {
  const auto envs = envs_of_all_rooms(300, 1);
  const Observation o = envs[4]->reset(all_rooms(1)[4]);
  const std::vector<std::uint8_t> rgb0(o.rgb.begin(), o.rgb.end());
  const std::vector<float> depth0(o.depth.begin(), o.depth.end());
  std::vector<std::uint8_t> rgb = rgb0;
  std::vector<float> depth = depth0;
  SensorNoise noise(world_defaults(2).sensor);
  std::uint64_t step = 0;
  for (auto _ : state) {
    // The copy back (about 5 us) is timed too: pausing the timer costs more than it.
    std::copy(rgb0.begin(), rgb0.end(), rgb.begin());
    std::copy(depth0.begin(), depth0.end(), depth.begin());
    noise.apply(1, step++, 300, 300, rgb, depth);
    benchmark::DoNotOptimize(depth.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_SensorNoise)->Unit(benchmark::kMicrosecond);

void BM_GenerateSceneWorld2(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(generate_scene(SceneSpec{static_cast<int>(seed % 30) + 1, seed, Category::kBox, world_defaults(2)}));
    ++seed;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_GenerateSceneWorld2)->Unit(benchmark::kMillisecond);

// One frame drawn in state.range(1) parts (Renderer::draw_part) one after another: what splitting a frame
// between threads (aos.VectorEnv) costs in repeated triangle setup. Compare with bands = 1.
void BM_StepInBands(benchmark::State& state) {
  const auto envs = envs_of_all_rooms(static_cast<int>(state.range(0)));
  const int bands = static_cast<int>(state.range(1));
  Random rng(3);
  size_t i = 0;
  for (auto _ : state) {
    Env& env = *envs[(i++ / 16) % envs.size()];
    if (env.begin_step(static_cast<Action>(rng.index(kActionCount)))) {
      for (int b = 0; b < bands; ++b) env.draw_part(b, bands);
    }
    benchmark::DoNotOptimize(env.finish_step().observation.depth.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_StepInBands)->Args({300, 1})->Args({300, 2})->Args({300, 4})->Args({300, 8})->Unit(benchmark::kMicrosecond);

void BM_GenerateScene(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(generate_scene(SceneSpec{static_cast<int>(seed % 30) + 1, seed, Category::kBox}));
    ++seed;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_GenerateScene)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace aos::sim

BENCHMARK_MAIN();
