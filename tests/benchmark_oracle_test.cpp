// The oracle on a hand-built room with known shortest lengths, against plain BFS, and
// replayed through the actions.
#include <algorithm>

#include <gtest/gtest.h>

#include "src/benchmark/oracle.h"
#include "src/sim/mesh_builder.h"

namespace aos::benchmark {
namespace {

// A 10 x 10 m room with a tall box target at (5, 7); a viewpoint at (5, 5).
struct Room {
  sim::Scene scene;
  std::unique_ptr<geometry::FreeSpace> free_space;
  std::unique_ptr<sim::TargetViews> views;
  std::vector<Eigen::Vector2d> viewpoints = {{5.0, 5.0}};
  OracleOptions options;
  Eigen::Vector3d target_center{5, 0.6, 7};

  Room() {
    scene.spec = sim::SceneSpec{1, 1, sim::Category::kBox};
    scene.room.floor = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    sim::MeshBuilder b(scene.mesh, 1, {5, 0, 7}, 0.0);
    b.box({0, 0.6, 0}, {0.5, 1.2, 0.5}, sim::Surface{});
    sim::SceneObject target;
    target.instance_id = 1;
    target.category = sim::Category::kBox;
    target.box = b.finish();
    target.parts = b.parts();
    scene.room.obstacles.push_back(geometry::obstacle_from_box(target.parts[0], 1));
    scene.objects.push_back(target);
    scene.target_instance = 1;
    free_space = std::make_unique<geometry::FreeSpace>(scene.room);
    views = std::make_unique<sim::TargetViews>(scene, geometry::PinholeCamera{});
    options.viewpoint_tolerance_m = 0.3;
    options.max_range_m = 3.0;
  }
  OracleResult search(const sim::AgentPose& start, bool heuristic = true) const {
    return find_shortest_view(start, *free_space, *views, target_center, viewpoints, options, {}, heuristic);
  }
};

sim::AgentPose replay(const Room& room, sim::AgentPose pose, const std::vector<sim::Action>& actions) {
  for (const sim::Action a : actions) {
    const sim::ActionOutcome out = sim::apply_action(pose, a, *room.free_space);
    EXPECT_TRUE(out.success);
    pose = out.pose;
  }
  return pose;
}

TEST(Oracle, KnownShortestLengths) {
  const Room room;
  // Facing the target 5 m away: 11 moves bring the camera from z = 2 to 4.75 (>= 4.7).
  const OracleResult ahead = room.search({5, 2, 0, 0});
  ASSERT_EQ(ahead.status, OracleStatus::kFound);
  EXPECT_EQ(ahead.actions.size(), 11u);
  // Facing away: 11 moves back plus three 45-degree turns, which leave the target at the
  // image border, half in view (above the 0.4 threshold); a full half turn would be 15.
  const OracleResult away = room.search({5, 2, 180, 0});
  ASSERT_EQ(away.status, OracleStatus::kFound);
  EXPECT_EQ(away.actions.size(), 14u);
  EXPECT_EQ(std::count(away.actions.begin(), away.actions.end(), sim::Action::kMoveBack), 11);
  // With a threshold that needs the target well inside the image, the half turn is needed.
  Room strict;
  strict.options.min_visible_fraction = 0.9;
  EXPECT_EQ(strict.search({5, 2, 180, 0}).actions.size(), 15u);
  // Already at a good view: the empty sequence.
  const OracleResult there = room.search({5, 5, 0, 0});
  ASSERT_EQ(there.status, OracleStatus::kFound);
  EXPECT_TRUE(there.actions.empty());
  EXPECT_GE(there.final_visible_fraction, room.options.min_visible_fraction);
}

TEST(Oracle, ReplayReachesAGoal) {
  const Room room;
  for (const sim::AgentPose& start : {sim::AgentPose{2, 2, 45, 30}, sim::AgentPose{8, 3, 270, -30},
                                      sim::AgentPose{1, 9, 135, 60}}) {
    const OracleResult r = room.search(start);
    ASSERT_EQ(r.status, OracleStatus::kFound);
    const sim::AgentPose end = replay(room, start, r.actions);
    EXPECT_NEAR(end.x, r.final_pose.x, 1e-12);
    EXPECT_NEAR(end.z, r.final_pose.z, 1e-12);
    EXPECT_EQ(end.yaw_deg, r.final_pose.yaw_deg);
    EXPECT_EQ(end.horizon_deg, r.final_pose.horizon_deg);
    EXPECT_TRUE(is_goal(end, room.views->visible_fraction(end), room.target_center, room.viewpoints, room.options));
  }
}

TEST(Oracle, NeverBeatsBreadthFirstSearch) {
  const Room room;
  for (const sim::AgentPose& start : {sim::AgentPose{5, 4, 90, 0}, sim::AgentPose{4.5, 4.2, 225, 30},
                                      sim::AgentPose{5.6, 4.5, 0, -30}, sim::AgentPose{5, 3.9, 180, 0}}) {
    const OracleResult astar = room.search(start, true);
    const OracleResult bfs = room.search(start, false);
    ASSERT_EQ(astar.status, OracleStatus::kFound);
    ASSERT_EQ(bfs.status, OracleStatus::kFound);
    EXPECT_EQ(astar.actions.size(), bfs.actions.size());
    EXPECT_LE(astar.expansions, bfs.expansions);
  }
}

TEST(Oracle, ReportsNoPathAndTheExpansionLimit) {
  Room room;
  room.options.min_visible_fraction = 1.01;  // unreachable
  room.options.max_length = 3;
  EXPECT_EQ(room.search({5, 4.5, 0, 0}).status, OracleStatus::kNoPath);
  room.options.max_length = 60;
  room.options.max_expansions = 50;
  EXPECT_EQ(room.search({5, 2, 0, 0}).status, OracleStatus::kExpansionLimit);
}

}  // namespace
}  // namespace aos::benchmark
