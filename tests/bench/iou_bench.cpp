// IoU throughput: `iou_bench` (Release). items_per_second is pairs per second on one core.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "geometry/box_iou.h"

namespace aos::geometry {
namespace {

// Overlapping random pairs: centres within 1 m, sizes 0.2-2 m; yaw-only (the AOS case:
// gravity-aligned objects) or a general 3D rotation.
std::vector<std::pair<OrientedBox, OrientedBox>> make_pairs(bool yaw_only, int count) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> center(-0.5, 0.5), size(0.2, 2.0), yaw(-3.14, 3.14);
  std::normal_distribution<double> normal;
  auto box = [&]() {
    const Eigen::Vector3d c(center(rng), center(rng), center(rng));
    const Eigen::Vector3d s(size(rng), size(rng), size(rng));
    if (yaw_only) return box_from_yaw(c, s, yaw(rng));
    return box_from_quaternion(c, s, {normal(rng), normal(rng), normal(rng), normal(rng)});
  };
  std::vector<std::pair<OrientedBox, OrientedBox>> pairs;
  for (int i = 0; i < count; ++i) pairs.emplace_back(box(), box());
  return pairs;
}

template <IouResult (*Iou)(const OrientedBox&, const OrientedBox&)>
void run(benchmark::State& state, bool yaw_only) {
  const auto pairs = make_pairs(yaw_only, 1024);
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & 1023];
    sum += Iou(a, b).iou;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}

void BM_IouFastYaw(benchmark::State& s) { run<box_iou_fast>(s, true); }
void BM_IouFastRotated(benchmark::State& s) { run<box_iou_fast>(s, false); }
void BM_IouExactYaw(benchmark::State& s) { run<box_iou_exact>(s, true); }
void BM_IouExactRotated(benchmark::State& s) { run<box_iou_exact>(s, false); }
BENCHMARK(BM_IouFastYaw);
BENCHMARK(BM_IouFastRotated);
BENCHMARK(BM_IouExactYaw);
BENCHMARK(BM_IouExactRotated);

}  // namespace
}  // namespace aos::geometry

BENCHMARK_MAIN();
