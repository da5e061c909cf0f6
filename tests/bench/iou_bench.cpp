// IoU throughput: `iou_bench` (Release). items_per_second is pairs per second on one core.
#include <random>
#include <vector>

#include <Eigen/Geometry>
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

// A prediction near its ground truth (the reward case): B is A shifted by up to 10% of its
// size, resized by up to 10% and turned by up to 10 degrees about a random axis (mean
// IoU 0.71, against 0.10 for make_pairs).
std::vector<std::pair<OrientedBox, OrientedBox>> make_near_pairs(int count) {
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), size(0.2, 2.0);
  std::normal_distribution<double> normal;
  std::vector<std::pair<OrientedBox, OrientedBox>> pairs;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d s(size(rng), size(rng), size(rng));
    const OrientedBox a = box_from_quaternion(Eigen::Vector3d::Zero(), s,
                                              {normal(rng), normal(rng), normal(rng), normal(rng)});
    const Eigen::Vector3d shift(0.1 * s.x() * unit(rng), 0.1 * s.y() * unit(rng),
                                0.1 * s.z() * unit(rng));
    const Eigen::Vector3d resize(1 + 0.1 * unit(rng), 1 + 0.1 * unit(rng), 1 + 0.1 * unit(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.1745 * unit(rng), axis).toRotationMatrix();
    pairs.emplace_back(a, box_from_rotation(a.rotation * shift, s.cwiseProduct(resize),
                                            turn * a.rotation));
  }
  return pairs;
}

template <IouResult (*Iou)(const OrientedBox&, const OrientedBox&)>
void run_pairs(benchmark::State& state,
               const std::vector<std::pair<OrientedBox, OrientedBox>>& pairs) {
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & 1023];
    sum += Iou(a, b).iou;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  double iou_sum = 0.0;
  for (const auto& [a, b] : pairs) iou_sum += Iou(a, b).iou;
  state.counters["mean_iou"] = iou_sum / static_cast<double>(pairs.size());
}

template <IouResult (*Iou)(const OrientedBox&, const OrientedBox&)>
void run(benchmark::State& state, bool yaw_only) {
  run_pairs<Iou>(state, make_pairs(yaw_only, 1024));
}

void BM_IouFastYaw(benchmark::State& s) { run<box_iou_fast>(s, true); }
void BM_IouFastRotated(benchmark::State& s) { run<box_iou_fast>(s, false); }
void BM_IouFastRotatedNearMatch(benchmark::State& s) {
  run_pairs<box_iou_fast>(s, make_near_pairs(1024));
}
void BM_IouExactYaw(benchmark::State& s) { run<box_iou_exact>(s, true); }
void BM_IouExactRotated(benchmark::State& s) { run<box_iou_exact>(s, false); }
BENCHMARK(BM_IouFastYaw);
BENCHMARK(BM_IouFastRotated);
BENCHMARK(BM_IouFastRotatedNearMatch);
BENCHMARK(BM_IouExactYaw);
BENCHMARK(BM_IouExactRotated);

}  // namespace
}  // namespace aos::geometry

BENCHMARK_MAIN();
