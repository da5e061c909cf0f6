// CMP's egocentric map (src/plan/egocentric_map.h): the crop's frame for every yaw, a real
// frame's free and occupied cells against the room's true free space, and determinism.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/plan/egocentric_map.h"

namespace aos::plan {
namespace {

benchmark::Sample val_sample(int index) {
  const benchmark::BenchmarkConfig config;
  return benchmark::make_sample(config, config.splits[1], index);
}

// The coarse crop (CMP's second scale): a cell spans 3 x 3 accumulator cells, their rays
// summed and the belief their largest; evidence 1.5 m ahead is 2 coarse rows up.
TEST(EgocentricMap, TheCoarseCropSumsItsCellsAndKeepsTheBelief) {
  const benchmark::Sample s = val_sample(0);
  sim::Env env;
  const sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  EgocentricMap map;
  map.integrate(o);
  sim::AgentPose pose = o.pose;
  pose.yaw_deg = 90.0;
  const double yaw = pose.yaw_deg * M_PI / 180.0;
  const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw)), right(-std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d at = Eigen::Vector2d(pose.x, pose.z) + 1.5 * ahead + 0.25 * right;
  map.add_evidence(at.x(), at.y(), 0.4f);
  map.add_evidence(at.x(), at.y(), 0.3f);  // the largest stays
  const int S = 15, n = S * S;
  std::vector<float> coarse(static_cast<size_t>(EgocentricMap::kChannels * n));
  map.crop(pose, coarse.data(), 3, S);
  for (int i = 0; i < n; ++i) {
    const float belief = coarse[static_cast<size_t>(EgocentricMap::kBelief * n + i)];
    if (i == (S / 2 - 2) * S + S / 2) {
      EXPECT_FLOAT_EQ(belief, 0.4f);
    } else {
      EXPECT_EQ(belief, 0.0f) << "cell " << i;
    }
  }
  // The centre coarse cell's free fraction is that of the 3 x 3 cells around the agent.
  double free = 0.0, rays = 0.0;
  for (int a = -1; a <= 1; ++a) {
    for (int b = -1; b <= 1; ++b) {
      const Eigen::Vector2d p = Eigen::Vector2d(pose.x, pose.z) + 0.25 * a * ahead + 0.25 * b * right;
      const auto c = map.cell_of(p.x(), p.y());
      ASSERT_TRUE(c.has_value());
      free += map.free_count(*c), rays += map.free_count(*c) + map.occupied_count(*c);
    }
  }
  ASSERT_GT(rays, 0.0);
  EXPECT_NEAR(coarse[static_cast<size_t>(EgocentricMap::kFree * n + n / 2)], free / rays, 1e-6);
  EXPECT_THROW(map.crop(pose, coarse.data(), 2, S), std::invalid_argument);  // even scales are refused
}

// A detection 1 m ahead and 0.5 m to the right of the agent lands 4 rows up and 2 columns
// right of the centre when the agent faces along the grid, and within a cell's diagonal
// of that when it faces a diagonal.
TEST(EgocentricMap, TheCropIsInTheAgentsFrameForEveryYaw) {
  const benchmark::Sample s = val_sample(0);
  sim::Env env;
  const sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
  for (int k = 0; k < 8; ++k) {
    EgocentricMap map;
    map.integrate(o);  // centres the accumulator on the start
    sim::AgentPose pose = o.pose;
    pose.yaw_deg = 45.0 * k;
    const double yaw = pose.yaw_deg * M_PI / 180.0;
    const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw)), right(-std::cos(yaw), std::sin(yaw));
    const Eigen::Vector2d at = Eigen::Vector2d(pose.x, pose.z) + 1.0 * ahead + 0.5 * right;
    geometry::OrientedBox box;
    box.center = Eigen::Vector3d(at.x(), 0.3, at.y());
    map.add_detection(box, 0.7);
    const int S = map.options().size, n = S * S;
    std::vector<float> crop(static_cast<size_t>(EgocentricMap::kChannels * n));
    map.crop(pose, crop.data());
    int hits = 0;
    const double cell = map.options().cell_m;
    for (int i = 0; i < n; ++i) {
      if (crop[static_cast<size_t>(EgocentricMap::kTarget * n + i)] > 0.0f) {
        ++hits;
        EXPECT_FLOAT_EQ(crop[static_cast<size_t>(EgocentricMap::kTarget * n + i)], 0.7f);
        if (k % 2 == 0) {  // facing along the grid: exactly that cell
          EXPECT_EQ(i / S, S / 2 - 4) << "yaw " << pose.yaw_deg;
          EXPECT_EQ(i % S, S / 2 + 2) << "yaw " << pose.yaw_deg;
        } else {  // diagonal: the rotated lookup quantises twice, so within a cell's diagonal
          const Eigen::Vector2d offset((S / 2 - i / S) * cell, (i % S - S / 2) * cell);
          EXPECT_LE((offset - Eigen::Vector2d(1.0, 0.5)).norm(), std::sqrt(2.0) * cell + 1e-9) << "yaw " << pose.yaw_deg;
        }
      }
    }
    EXPECT_GE(hits, 1) << "yaw " << pose.yaw_deg;
    EXPECT_LE(hits, k % 2 == 0 ? 1 : 2) << "yaw " << pose.yaw_deg;
  }
}

TEST(EgocentricMap, AFrameMarksFreeFloorAndTheRoomsObstacles) {
  for (int index = 0; index < 3; ++index) {
    const benchmark::Sample s = val_sample(index);
    SCOPED_TRACE(s.id);
    sim::Env env;
    sim::Observation o = env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start);
    EgocentricMap map;
    map.integrate(o);
    o = env.step(sim::Action::kRotateLeft).observation;
    map.integrate(o);
    const geometry::FreeSpace& truth = sim::EnvGroundTruth::free_space(env);
    const int W = map.options().world_cells;
    const double cell = map.options().cell_m;
    int occupied = 0, occupied_blocked = 0, free = 0, free_open = 0;
    const Eigen::Vector3d eye = o.X_WC.translation();
    for (int cz = 0; cz < W; ++cz) {
      for (int cx = 0; cx < W; ++cx) {
        const Eigen::Vector2i c(cx, cz);
        const float f = map.free_count(c), occ = map.occupied_count(c);
        if (f + occ == 0.0f) continue;
        // The cell's centre in the world, from the map's own lookup.
        const Eigen::Vector2d centre(eye.x() + (cx - W / 2) * cell, eye.z() + (cz - W / 2) * cell);
        ASSERT_EQ(map.cell_of(centre.x(), centre.y()), c);
        if (occ > f) ++occupied, occupied_blocked += !truth.is_free(centre);
        if (f > 4 * occ) ++free, free_open += truth.clearance(centre) > -0.18;  // within a half-diagonal of the floor
      }
    }
    ASSERT_GT(occupied, 20);
    ASSERT_GT(free, 100);
    // An agent's disc at a mostly-occupied cell would hit something. Mostly-free cells lie
    // on the room's open floor but for a few percent inside obstacle footprints (floor seen
    // under furniture) or just past the floor's edge (95.5 % and 94.7 % on two rooms here).
    EXPECT_GE(occupied_blocked, 0.9 * occupied) << occupied_blocked << " of " << occupied;
    EXPECT_GE(free_open, 0.92 * free) << free_open << " of " << free;
    // Behind the agent nothing was seen: the crop's back row centre is unseen.
    const int S = map.options().size, n = S * S;
    std::vector<float> crop(static_cast<size_t>(EgocentricMap::kChannels * n)), again(crop.size());
    map.crop(o.pose, crop.data());
    EXPECT_EQ(crop[static_cast<size_t>(EgocentricMap::kUnseen * n + (S - 1) * S + S / 2)], 1.0f);
    // The cell ahead of the agent was seen, and free and occupied fractions sum to one.
    const int ahead = (S / 2 - 1) * S + S / 2;
    EXPECT_EQ(crop[static_cast<size_t>(EgocentricMap::kUnseen * n + ahead)], 0.0f);
    EXPECT_FLOAT_EQ(crop[static_cast<size_t>(EgocentricMap::kFree * n + ahead)] +
                        crop[static_cast<size_t>(EgocentricMap::kOccupied * n + ahead)],
                    1.0f);
    // The same frames give the same bytes; reset forgets them.
    EgocentricMap other;
    other.integrate(env.reset(sim::SceneSpec{s.room, s.seed, s.target}, s.start));
    other.integrate(env.step(sim::Action::kRotateLeft).observation);
    other.crop(o.pose, again.data());
    EXPECT_EQ(std::memcmp(crop.data(), again.data(), crop.size() * sizeof(float)), 0);
    other.reset();
    other.crop(o.pose, again.data());
    for (int i = 0; i < n; ++i) EXPECT_EQ(again[static_cast<size_t>(EgocentricMap::kUnseen * n + i)], 1.0f);
  }
}

TEST(EgocentricMap, BadOptionsAreRefused) {
  EgocentricMapOptions even;
  even.size = 14;
  EXPECT_THROW(EgocentricMap{even}, std::invalid_argument);
  EgocentricMapOptions small;
  small.world_cells = 10;
  EXPECT_THROW(EgocentricMap{small}, std::invalid_argument);
}

}  // namespace
}  // namespace aos::plan
