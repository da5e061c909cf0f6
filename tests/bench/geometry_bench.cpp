// Ray casting and free-space throughput: `geometry_bench` (Release).
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "geometry/room.h"
#include "geometry/visibility.h"

namespace aos::geometry {
namespace {

// ~1,000 triangles: 84 boxes scattered in a 6 x 3 x 6 m room, like a furnished room.
SceneMesh furnished_scene() {
  SceneMesh mesh;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> x(0.5, 5.5), y(0.1, 2.0), size(0.1, 1.0), yaw(-3, 3);
  for (int i = 0; i < 84; ++i) {
    append_box(mesh, box_from_yaw({x(rng), y(rng), x(rng)}, {size(rng), size(rng), size(rng)}, yaw(rng)), i);
  }
  return mesh;
}

void BM_RayFirstHit(benchmark::State& state) {
  const SceneMesh mesh = furnished_scene();
  const RayCaster caster(mesh);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Vector3d> directions(4096);
  for (auto& d : directions) d = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  const Eigen::Vector3d eye(3.0, 1.5, 3.0);
  size_t i = 0, hits = 0;
  for (auto _ : state) {
    hits += caster.first_hit(eye, directions[i++ & 4095]).has_value();
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["triangles"] = caster.triangle_count();
}
BENCHMARK(BM_RayFirstHit);

// 256 target samples seen from a corner; `options` picks first hits skipping the target
// (default) or segment queries on a tree of its occluders (exclude_object = 10).
void run_visible_fraction(benchmark::State& state, RayCasterOptions options) {
  const SceneMesh mesh = furnished_scene();
  const RayCaster caster(mesh, options);
  const SurfaceSamples samples = sample_surface(mesh, 10, 256);
  const Eigen::Isometry3d X_WC = camera_pose({0.2, 1.5, 0.2}, 0.785, 0.2);
  for (auto _ : state) {
    benchmark::DoNotOptimize(visible_fraction(caster, samples, 10, X_WC, PinholeCamera{}));
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
void BM_VisibleFraction256Samples(benchmark::State& state) { run_visible_fraction(state, {}); }
void BM_VisibleFraction256SamplesOccluderTree(benchmark::State& state) {
  run_visible_fraction(state, RayCasterOptions{.exclude_object = 10});
}
BENCHMARK(BM_VisibleFraction256Samples);
BENCHMARK(BM_VisibleFraction256SamplesOccluderTree);

void BM_FreeSpaceMove(benchmark::State& state) {
  RoomGeometry room;
  room.floor = {{0, 0}, {8, 0}, {8, 4}, {4, 4}, {4, 8}, {0, 8}};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> x(0.5, 7.5), size(0.05, 1.5), yaw(-3, 3);
  for (int i = 0; i < 40; ++i) {
    room.obstacles.push_back(obstacle_from_box(
        box_from_yaw({x(rng), 0.4, x(rng)}, {size(rng), 0.8, size(rng)}, yaw(rng)), i));
  }
  const FreeSpace space(room);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> moves;
  std::uniform_real_distribution<double> angle(0, 6.283);
  while (moves.size() < 1024) {
    const Eigen::Vector2d p(x(rng), x(rng));
    const double a = angle(rng);
    moves.emplace_back(p, p + 0.25 * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  size_t i = 0, free_moves = 0;
  for (auto _ : state) {
    const auto& [from, to] = moves[i++ & 1023];
    free_moves += space.is_move_free(from, to);
  }
  benchmark::DoNotOptimize(free_moves);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_FreeSpaceMove);

}  // namespace
}  // namespace aos::geometry

BENCHMARK_MAIN();
