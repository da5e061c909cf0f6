// Hot paths allocate nothing: a counting global operator new around 2,000 simulator steps,
// fast IoU on random, yaw-only and shared-face pairs, and ground-truth visibility on a
// target's occluder tree (own binary, since replacing operator new affects the whole
// program).
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <vector>
#include <new>

#include <gtest/gtest.h>

#include "tests/counting_new.h"

#include "geometry/box_iou.h"
#include "src/common/random.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

using aos::testing_support::g_allocations;

namespace aos::sim {
namespace {

TEST(Allocation, StepsAllocateNothing) {
  for (const int world : {1, 2}) {
    for (const int size : {300, 128}) {
      EnvOptions options;
      options.camera.width = options.camera.height = size;
      Env env(options);
      WorldOptions w = world_defaults(world);
      w.actuation.multiplier = world == 2 ? 1.0 : 0.0;  // world 2 with every noise on
      env.reset(SceneSpec{9, 1, Category::kWateringCan, w});
      Random rng(5);
      env.step(Action::kRotateLeft);  // warm-up
      const long before = g_allocations.load();
      for (int i = 0; i < 2000; ++i) env.step(static_cast<Action>(rng.index(kActionCount)));
      EXPECT_EQ(g_allocations.load() - before, 0) << "world " << world << ", " << size << " px";
    }
  }
}

TEST(Allocation, FastIouAllocatesNothing) {
  Random rng(3);
  auto box = [&](bool yaw_only) {
    const Eigen::Vector3d c(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    const Eigen::Vector3d s(0.2 + rng.uniform(), 0.2 + rng.uniform(), 0.2 + rng.uniform());
    if (yaw_only) return geometry::box_from_yaw(c, s, 6.0 * rng.uniform());
    return geometry::box_from_quaternion(
        c, s, {rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5, 0.5});
  };
  std::vector<std::pair<geometry::OrientedBox, geometry::OrientedBox>> pairs;
  for (int i = 0; i < 900; ++i) {
    const geometry::OrientedBox a = box(i % 3 == 0);
    geometry::OrientedBox b = i % 3 == 2 ? a : box(i % 3 == 0);
    if (i % 3 == 2) b.center += 0.5 * a.size.x() * a.rotation.col(0);  // shared faces
    pairs.emplace_back(a, b);
  }
  double sum = 0.0;
  const long before = g_allocations.load();
  for (const auto& [a, b] : pairs) sum += geometry::box_iou_fast(a, b).iou;
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(sum, 100.0);  // the pairs overlap
}

TEST(Allocation, VisibilityOnTheOccluderTreeAllocatesNothing) {
  const Scene scene = generate_scene(SceneSpec{4, 2, Category::kStatue});
  const TargetViews views(scene, geometry::PinholeCamera{});
  const Eigen::Vector3d target = scene.object(scene.target_instance).box.center;
  double sum = views.visible_fraction(AgentPose{target.x() + 1.5, target.z(), 270.0, 0});
  const long before = g_allocations.load();
  for (int i = 0; i < 200; ++i) {
    const double angle = 0.0314 * i;
    AgentPose pose{target.x() + 1.5 * std::sin(angle), target.z() + 1.5 * std::cos(angle),
                   std::fmod(180.0 + angle * 57.29577951308232, 360.0), 30};
    sum += views.visible_fraction(pose);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace aos::sim
