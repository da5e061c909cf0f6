// The eight actions: exact geometry, horizon limits, collisions, and 10,000 seeded random
// steps in every room that never leave the free space.
#include <cmath>
#include <cstddef>
#include <cstring>

#include <gtest/gtest.h>

#include "src/common/error.h"
#include "src/common/random.h"
#include "src/sim/agent.h"
#include "src/sim/scene.h"

namespace aos::sim {
namespace {

geometry::FreeSpace open_room() {
  geometry::RoomGeometry room;
  room.floor = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  room.obstacles.push_back(geometry::obstacle_from_box(geometry::box_from_yaw({5, 0.4, 7}, {1, 0.8, 1}, 0)));
  return geometry::FreeSpace(room);
}

TEST(Actions, NamesRoundTrip) {
  for (int i = 0; i < kActionCount; ++i) {
    const Action a = static_cast<Action>(i);
    EXPECT_EQ(action_from_name(action_name(a)), a);
  }
  EXPECT_FALSE(action_from_name("Jump").has_value());
  EXPECT_EQ(action_name(Action::kLookDown), "LookDown");
}

struct MoveCase {
  Action action;
  double yaw_deg;
  double dx, dz;
};

TEST(Actions, MovesAreQuarterMetresInTheAgentFrame) {
  const geometry::FreeSpace space = open_room();
  const double s = 0.25, d = 0.25 * std::sqrt(0.5);
  const MoveCase cases[] = {
      {Action::kMoveAhead, 0, 0, s},      {Action::kMoveBack, 0, 0, -s},     {Action::kMoveRight, 0, -s, 0},
      {Action::kMoveLeft, 0, s, 0},       {Action::kMoveAhead, 90, s, 0},    {Action::kMoveRight, 90, 0, s},
      {Action::kMoveAhead, 45, d, d},     {Action::kMoveBack, 225, d, d},    {Action::kMoveLeft, 180, -s, 0},
  };
  for (const MoveCase& c : cases) {
    const AgentPose start{3.0, 3.0, c.yaw_deg, 30};
    const ActionOutcome out = apply_action(start, c.action, space);
    EXPECT_TRUE(out.success);
    EXPECT_NEAR(out.pose.x - start.x, c.dx, 1e-15) << action_name(c.action) << " at " << c.yaw_deg;
    EXPECT_NEAR(out.pose.z - start.z, c.dz, 1e-15) << action_name(c.action) << " at " << c.yaw_deg;
    EXPECT_EQ(out.pose.yaw_deg, start.yaw_deg);
    EXPECT_EQ(out.pose.horizon_deg, 30);
  }
}

TEST(Actions, RotationsAndLooksAndTheirLimits) {
  const geometry::FreeSpace space = open_room();
  AgentPose p{3, 3, 0, 0};
  p = apply_action(p, Action::kRotateLeft, space).pose;
  EXPECT_EQ(p.yaw_deg, 45.0);
  p = apply_action(p, Action::kRotateRight, space).pose;
  p = apply_action(p, Action::kRotateRight, space).pose;
  EXPECT_EQ(p.yaw_deg, 315.0);
  for (const int expected : {30, 60}) {
    p = apply_action(p, Action::kLookDown, space).pose;
    EXPECT_EQ(p.horizon_deg, expected);
  }
  const ActionOutcome too_low = apply_action(p, Action::kLookDown, space);
  EXPECT_FALSE(too_low.success);
  EXPECT_TRUE(too_low.failed);
  EXPECT_EQ(too_low.pose.horizon_deg, 60);
  p.horizon_deg = -30;
  const ActionOutcome too_high = apply_action(p, Action::kLookUp, space);
  EXPECT_TRUE(too_high.failed);
  EXPECT_EQ(too_high.pose.horizon_deg, -30);
}

TEST(Actions, CollisionsLeaveThePoseUnchanged) {
  const geometry::FreeSpace space = open_room();
  const AgentPose near_wall{0.3, 5, 270, 0};  // facing -x, 0.1 m of slack to the wall
  const ActionOutcome out = apply_action(near_wall, Action::kMoveAhead, space);
  EXPECT_FALSE(out.success);
  EXPECT_TRUE(out.collided);
  EXPECT_EQ(out.pose.x, near_wall.x);
  EXPECT_EQ(out.pose.z, near_wall.z);
  // The table at (5, 7): its edge is at z = 6.5, so from z = 6.1 a step ahead collides.
  EXPECT_TRUE(apply_action({5, 6.1, 0, 0}, Action::kMoveAhead, space).collided);
  EXPECT_FALSE(apply_action({5, 6.1, 180, 0}, Action::kMoveAhead, space).collided);
}

TEST(Actions, TenThousandRandomStepsInEveryRoomStayFree) {
  for (int room = 1; room <= kRoomCount; ++room) {
    const Scene scene = generate_scene(SceneSpec{room, 11, target_categories()[room % 6]});
    const geometry::FreeSpace space(scene.room);
    Random rng(static_cast<std::uint64_t>(room));
    // A free start: the generator's default pose sampling, inlined.
    AgentPose pose;
    do {
      pose.x = rng.uniform(scene.room.floor[0].x(), scene.room.floor[2].x());
      pose.z = rng.uniform(0.0, 10.0);
    } while (!space.is_free({pose.x, pose.z}));
    int moves = 0;
    for (int i = 0; i < 10000; ++i) {
      const ActionOutcome out = apply_action(pose, static_cast<Action>(rng.index(kActionCount)), space);
      pose = out.pose;
      moves += out.success && !out.failed;
      ASSERT_TRUE(space.is_free({pose.x, pose.z})) << "room " << room << " step " << i;
    }
    EXPECT_GT(moves, 5000) << "room " << room;
  }
}

// The flag texts of aos_sim (found by tests/fuzz/fuzz_agent_text: a newline in the text
// made the error two lines).
TEST(FlagText, PosesAndActionListsParseOrGiveOneLine) {
  const AgentPose p = parse_pose_text(" 2.5,3 ,1e1,-30", "--start");
  EXPECT_EQ(p.x, 2.5);
  EXPECT_EQ(p.z, 3.0);
  EXPECT_EQ(p.yaw_deg, 10.0);
  EXPECT_EQ(p.horizon_deg, -30);
  EXPECT_EQ(parse_action_list("MoveAhead,LookDown", "--actions"),
            (std::vector<Action>{Action::kMoveAhead, Action::kLookDown}));
  EXPECT_TRUE(parse_action_list("", "--actions").empty());
  auto error_of = [](auto&& parse) -> std::string {
    try {
      parse();
    } catch (const InputError& e) {
      return e.what();
    }
    return "<no error>";
  };
  for (const char* bad : {"1,2,3", "1,2,3,4,5", "nan,0,0,0", "1,2,inf,0", "1,2,3,0.5", "1,2,3,0x", "1e999,0,0,0"}) {
    EXPECT_EQ(error_of([&] { parse_pose_text(bad, "--start"); }).rfind("--start: ", 0), 0u) << bad;
  }
  const std::string message = error_of([] { parse_action_list("MoveAhead,Move\nAhead\x01", "--actions"); });
  EXPECT_EQ(message, "--actions: unknown action 'Move\\nAhead\\x01' (MoveAhead, MoveBack, MoveLeft, MoveRight, "
                     "RotateLeft, RotateRight, LookUp, LookDown)");
  EXPECT_EQ(one_line(std::string(5000, 'a')).size(), 4096u + 3u);
}

// A pose's byte copy (the checkpoints' environments) is a function of its fields alone.
TEST(AgentPoseBytes, ThePaddingIsZeroedSoThatEqualPosesHaveEqualBytes) {
  static_assert(sizeof(AgentPose) == 32, "3 doubles, an int and 4 bytes of padding");
  AgentPose dirty;
  std::memset(static_cast<void*>(&dirty), 0xAB, sizeof dirty);
  dirty.x = 1.25, dirty.z = -2.5, dirty.yaw_deg = 90.0, dirty.horizon_deg = 30;
  const AgentPose clean = with_zero_padding(dirty);
  unsigned char bytes[sizeof(AgentPose)];
  std::memcpy(bytes, &clean, sizeof bytes);
  for (size_t k = offsetof(AgentPose, horizon_deg) + sizeof(int); k < sizeof bytes; ++k) EXPECT_EQ(bytes[k], 0) << k;
  EXPECT_EQ(clean.x, 1.25);
  EXPECT_EQ(clean.z, -2.5);
  EXPECT_EQ(clean.yaw_deg, 90.0);
  EXPECT_EQ(clean.horizon_deg, 30);
}

}  // namespace
}  // namespace aos::sim
