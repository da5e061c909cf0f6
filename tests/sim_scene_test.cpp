// Scene generation: determinism, the target's uniqueness, validity of every room for many
// seeds (no interpenetration, targets resting on supports, free start poses, targets
// visible from some free pose) and bad input.
#include <algorithm>
#include <thread>

#include <gtest/gtest.h>

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/sim/shapes.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

namespace aos::sim {
namespace {

bool is_structure(Category c) { return c <= Category::kWindow; }

// Seeds per room for the validity sweep (issue 3 asks for 200).
constexpr int kSeedsPerRoom = 200;

struct Report {
  int scenes = 0, pairs_checked = 0;
  double min_best_fraction = 1.0;
  std::string failure;
};

void check_scene(const Scene& scene, Report& report) {
  auto fail = [&](const std::string& what) {
    if (report.failure.empty()) {
      report.failure = "room " + std::to_string(scene.spec.room) + " seed " + std::to_string(scene.spec.seed) +
                       " target " + std::string(category_name(scene.spec.target)) + ": " + what;
    }
  };
  // Exactly one object of the target category, and it is the target.
  int count = 0;
  for (const SceneObject& o : scene.objects) count += o.category == scene.spec.target;
  if (count != 1) fail("has " + std::to_string(count) + " objects of the target category");
  const SceneObject& target = scene.object(scene.target_instance);
  if (target.category != scene.spec.target) fail("target instance has the wrong category");

  // No two objects interpenetrate (rugs are decals under furniture; structure bounds the
  // room). Parts of one object may overlap each other.
  std::vector<std::pair<const SceneObject*, const geometry::OrientedBox*>> parts;
  for (const SceneObject& o : scene.objects) {
    if (is_structure(o.category) || o.category == Category::kRug) continue;
    for (const auto& p : o.parts) parts.emplace_back(&o, &p);
  }
  for (size_t i = 0; i < parts.size(); ++i) {
    for (size_t j = i + 1; j < parts.size(); ++j) {
      if (parts[i].first == parts[j].first) continue;
      const geometry::OrientedBox& a = *parts[i].second;
      const geometry::OrientedBox& b = *parts[j].second;
      const double reach = 0.5 * (a.size.norm() + b.size.norm());
      if ((a.center - b.center).squaredNorm() > reach * reach) continue;
      ++report.pairs_checked;
      const double v = geometry::box_iou_fast(a, b).intersection_volume;
      if (v > 1e-9) {
        fail(std::string(category_name(parts[i].first->category)) + " " + std::to_string(parts[i].first->instance_id) +
             " interpenetrates " + std::string(category_name(parts[j].first->category)) + " " +
             std::to_string(parts[j].first->instance_id) + " (" + std::to_string(v) + " m3)");
      }
    }
  }

  // The target rests on its support: its lowest point at the top of a part of the support
  // (the floor at y = 0) that lies under the target (a newspaper may bridge two cushions).
  const double bottom = target.box.center.y() - target.box.size.y() / 2;
  if (target.support == 0) {
    if (std::abs(bottom) > 1e-6) fail("target on the floor floats at y = " + std::to_string(bottom));
  } else {
    bool rests = false;
    for (const auto& part : scene.object(target.support).parts) {
      const double top = part.center.y() + part.size.y() / 2;
      const Eigen::Vector3d local = part.rotation.transpose() * (target.box.center - part.center);
      const double reach = 0.5 * std::min(target.box.size.x(), target.box.size.z());
      if (std::abs(top - bottom) < 1e-6 && std::abs(local.x()) <= part.size.x() / 2 + reach &&
          std::abs(local.z()) <= part.size.z() / 2 + reach) {
        rests = true;
      }
    }
    if (!rests) fail("target does not rest on its support " + std::to_string(target.support));
  }

  // A free start pose and a free pose that sees the target.
  const geometry::FreeSpace space(scene.room);
  const AgentPose start = default_start_pose(scene, space, scene.spec.seed);
  if (!space.is_free({start.x, start.z})) fail("start pose is not free");
  TargetViewOptions options;
  options.samples = 64;
  const TargetViews views(scene, geometry::PinholeCamera{}, options);
  const auto best = views.best_view(space);
  if (!best || !(best->fraction > 0.0)) fail("target is not visible from any candidate free pose");
  if (best) report.min_best_fraction = std::min(report.min_best_fraction, best->fraction);
  ++report.scenes;
}

TEST(SceneValidity, EveryRoomManySeeds) {
  // Two threads, each a half of the rooms.
  Report reports[2];
  auto work = [&](int half) {
    for (int room = 1 + half; room <= kRoomCount; room += 2) {
      for (int seed = 0; seed < kSeedsPerRoom; ++seed) {
        const Category target = target_categories()[(room + seed) % 6];
        check_scene(generate_scene(SceneSpec{room, static_cast<std::uint64_t>(seed), target}), reports[half]);
        if (!reports[half].failure.empty()) return;
      }
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  for (const Report& r : reports) EXPECT_EQ(r.failure, "");
  EXPECT_EQ(reports[0].scenes + reports[1].scenes, kRoomCount * kSeedsPerRoom);
  EXPECT_GT(reports[0].pairs_checked + reports[1].pairs_checked, 100000);
  RecordProperty("min_best_visible_fraction",
                 std::to_string(std::min(reports[0].min_best_fraction, reports[1].min_best_fraction)));
}

// The generator sizes every candidate shape with a bounds-only builder (no triangles): it
// must give the box and parts a full build gives, bit for bit, for every category.
TEST(MeshBuilderTest, BoundsOnlyGivesTheFullBuildsBoxAndParts) {
  int shapes = 0;
  for (int c = static_cast<int>(Category::kSofa); c < kCategoryCount; ++c) {
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
      Random rng(seed);
      const Shape shape = make_shape(static_cast<Category>(c), rng, 1.0 + 0.05 * static_cast<double>(seed % 5));
      const Eigen::Vector3d position(1.5, 0.25, -2.0);
      RenderMesh mesh;
      MeshBuilder full(mesh, 7, position, 0.7);
      MeshBuilder bounds = MeshBuilder::bounds_only(position, 0.7);
      const geometry::OrientedBox a = emit(shape, full), b = emit(shape, bounds);
      ASSERT_GT(mesh.triangles.size(), 0u);
      EXPECT_EQ(a.center, b.center);
      EXPECT_EQ(a.size, b.size);
      EXPECT_EQ(a.rotation, b.rotation);
      ASSERT_EQ(full.parts().size(), bounds.parts().size());
      for (size_t k = 0; k < full.parts().size(); ++k) {
        EXPECT_EQ(full.parts()[k].center, bounds.parts()[k].center);
        EXPECT_EQ(full.parts()[k].size, bounds.parts()[k].size);
      }
      ++shapes;
    }
  }
  EXPECT_EQ(shapes, 20 * (kCategoryCount - static_cast<int>(Category::kSofa)));
}

TEST(Scene, DeterministicInRoomSeedAndTarget) {
  const Scene a = generate_scene(SceneSpec{5, 42, Category::kNewspaper});
  const Scene b = generate_scene(SceneSpec{5, 42, Category::kNewspaper});
  ASSERT_EQ(a.objects.size(), b.objects.size());
  ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
  EXPECT_TRUE(std::equal(a.mesh.positions.begin(), a.mesh.positions.end(), b.mesh.positions.begin()));
  const Scene c = generate_scene(SceneSpec{5, 43, Category::kNewspaper});
  EXPECT_FALSE(a.mesh.positions.size() == c.mesh.positions.size() &&
               std::equal(a.mesh.positions.begin(), a.mesh.positions.end(), c.mesh.positions.begin()));
}

// Every object box and mesh vertex of 30 scenes, hashed (FNV-1a over their bytes): the
// shipped benchmark's samples regenerate their scenes from (room, seed, target), so any
// change of these bytes invalidates it. The constant is gcc's. clang makes other scenes
// (it evaluates a call's arguments in the other order, and the generator draws several
// random numbers in one call's arguments: docs/reliability.md, "Scenes depend on the
// compiler"), so scripts/run-sanitizers leaves this test out of its clang tree until that
// is fixed.
// The generator's bytes, pinned: every object box and every mesh vertex, pattern
// coordinate, triangle and colour of each room with two targets, and every shape recipe
// for many seeds. The constant is gcc's and must not change with the compiler: C++ leaves
// the order of a call's arguments unspecified (gcc evaluates them right to left, clang left
// to right), so the generator draws each random number in a statement of its own.
TEST(Scene, SameBytesAsTheShippedBenchmarksScenes) {
  Fnv1a64 hash;
  for (int room = 1; room <= kRoomCount; ++room) {
    for (const int k : {0, 3}) {  // every target in 30 rooms, each room with two
      const Category target = target_categories()[static_cast<size_t>((room + k) % 6)];
      const Scene s = generate_scene(SceneSpec{room, static_cast<std::uint64_t>(room * 7 + k), target});
      for (const SceneObject& o : s.objects) {
        hash.value(o.instance_id), hash.value(o.category);
        hash.bytes(o.box.center.data(), sizeof(double) * 3);
        hash.bytes(o.box.size.data(), sizeof(double) * 3);
        hash.bytes(o.box.rotation.data(), sizeof(double) * 9);
      }
      const RenderMesh& m = s.mesh;
      hash.bytes(m.positions.data(), sizeof(Eigen::Vector3f) * m.positions.size());
      hash.bytes(m.pattern_uv.data(), sizeof(Eigen::Vector2f) * m.pattern_uv.size());
      for (const RenderTriangle& t : m.triangles) {
        hash.value(t.v), hash.value(t.instance), hash.value(t.pattern), hash.value(t.rgb_a), hash.value(t.rgb_b);
      }
    }
  }
  for (int c = static_cast<int>(Category::kSofa); c < kWorld1CategoryCount; ++c) {
    for (const double scale : {1.0, 2.0}) {
      Random rng(mix_seed(static_cast<std::uint64_t>(c), static_cast<std::uint64_t>(scale)));
      for (int i = 0; i < 60; ++i) {
        for (const Primitive& p : make_shape(static_cast<Category>(c), rng, scale).parts) {
          hash.value(p.kind), hash.value(p.angle), hash.value(p.r0), hash.value(p.r1), hash.value(p.height);
          hash.value(p.segments), hash.value(p.rings), hash.value(p.surface.pattern), hash.value(p.surface.period_m);
          hash.bytes(p.center.data(), sizeof(double) * 3);
          hash.bytes(p.size.data(), sizeof(double) * 3);
          hash.bytes(p.surface.color_a.data(), sizeof(float) * 3);
          hash.bytes(p.surface.color_b.data(), sizeof(float) * 3);
        }
      }
    }
  }
  EXPECT_EQ(hash.digest(), 0x96998269911e2d48ull) << "hash 0x" << std::hex << hash.digest();
}

TEST(Scene, RoomsHaveTheSpecifiedShapeAndContents) {
  int l_shaped = 0;
  for (int room = 1; room <= kRoomCount; ++room) {
    const Scene s = generate_scene(SceneSpec{room, 0, Category::kBox});
    double area = 0;
    const auto& f = s.room.floor;
    for (size_t i = 0, j = f.size() - 1; i < f.size(); j = i++) area += f[j].x() * f[i].y() - f[i].x() * f[j].y();
    area /= 2;
    EXPECT_GE(area, 20.0) << room;
    EXPECT_LE(area, 70.0) << room;
    EXPECT_GE(s.room.wall_height_m, 2.4);
    EXPECT_LE(s.room.wall_height_m, 3.0);
    l_shaped += f.size() == 6;
    int sofas = 0, distractors = 0;
    for (const SceneObject& o : s.objects) {
      sofas += o.category == Category::kSofa;
      distractors += o.category >= Category::kBook;
    }
    EXPECT_EQ(sofas, 1) << room;
    EXPECT_GE(distractors, 5) << room;
  }
  EXPECT_EQ(l_shaped, 10);
}

TEST(Scene, BadInput) {
  try {
    generate_scene(SceneSpec{31, 0, Category::kBox});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "room must be in 1..30, got 31");
  }
  EXPECT_THROW(generate_scene(SceneSpec{1, 0, Category::kSofa}), InputError);
  EXPECT_EQ(target_category("GarbageCan"), Category::kGarbageCan);
  EXPECT_FALSE(target_category("garbagecan").has_value());
  Env env;
  EXPECT_THROW(env.reset(SceneSpec{1, 0, Category::kBox}, AgentPose{-5, -5, 0, 0}), InputError);
  EXPECT_THROW(env.reset(SceneSpec{1, 0, Category::kBox}, AgentPose{1, 1, 0, 45}), InputError);
}

}  // namespace
}  // namespace aos::sim
