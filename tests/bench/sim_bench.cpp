// Simulator throughput: `sim_bench` (Release). One step = one random action + a full
// render (RGB, depth, instance ids); all 30 rooms, one thread. items_per_second = steps/s.
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "src/common/random.h"
#include "src/sim/env.h"

namespace aos::sim {
namespace {

const std::vector<std::shared_ptr<const Scene>>& all_rooms() {
  static const auto scenes = [] {
    std::vector<std::shared_ptr<const Scene>> s;
    for (int room = 1; room <= kRoomCount; ++room) {
      s.push_back(std::make_shared<const Scene>(generate_scene(SceneSpec{room, 0, target_categories()[room % 6]})));
    }
    return s;
  }();
  return scenes;
}

// One environment per room at size x size, reset to the room's scene.
std::vector<std::unique_ptr<Env>> envs_of_all_rooms(int size) {
  EnvOptions options;
  options.camera.width = options.camera.height = size;
  std::vector<std::unique_ptr<Env>> envs;
  for (const auto& scene : all_rooms()) {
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
