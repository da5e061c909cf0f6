// Free space: hand-built rooms with known answers, exact boundary cases, sweeps that must
// not tunnel, and bad input.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "geometry/room.h"
#include "src/common/error.h"

namespace aos::geometry {
namespace {

RoomGeometry rectangle_room(double width = 4.0, double depth = 3.0) {
  RoomGeometry room;
  room.floor = {{0, 0}, {width, 0}, {width, depth}, {0, depth}};
  return room;
}

// L-shape: a 6 x 6 square without its top-right 3 x 3 quarter.
RoomGeometry l_room() {
  RoomGeometry room;
  room.floor = {{0, 0}, {6, 0}, {6, 3}, {3, 3}, {3, 6}, {0, 6}};
  return room;
}

Obstacle square_obstacle(double cx, double cz, double half, double min_y = 0.0,
                         double max_y = 0.75) {
  return obstacle_from_box(box_from_yaw({cx, 0.5 * (min_y + max_y), cz},
                                        {2 * half, max_y - min_y, 2 * half}, 0.0));
}

struct FreeCase {
  const char* name;
  double x, z;
  bool free;
};

TEST(FreeSpace, RectangleRoomTable) {
  const FreeSpace space(rectangle_room());
  const FreeCase cases[] = {
      {"centre", 2.0, 1.5, true},
      {"exactly one radius from the wall", 0.2, 1.5, true},
      {"just inside one radius", std::nextafter(0.2, 0.0), 1.5, false},
      {"corner at radius on both walls", 0.2, 0.2, true},
      {"outside the floor", -1.0, 1.5, false},
      {"far wall", 3.9, 1.5, false},
  };
  for (const FreeCase& c : cases) {
    EXPECT_EQ(space.is_free({c.x, c.z}), c.free) << c.name;
  }
}

TEST(FreeSpace, LShapedRoomRespectsTheReflexCorner) {
  const FreeSpace space(l_room());
  EXPECT_TRUE(space.is_free({1.5, 1.5}));
  EXPECT_TRUE(space.is_free({1.5, 4.5}));
  EXPECT_FALSE(space.is_free({4.5, 4.5}));  // the missing quarter
  // Near the reflex corner (3, 3): a disc at (3.1, 3.1) pokes outside the floor.
  EXPECT_FALSE(space.is_free({3.1, 3.1}));
  EXPECT_FALSE(space.is_free({3.1, 2.9}));  // 0.1 from the edge z = 3
  EXPECT_TRUE(space.is_free({2.8, 2.8}));   // inside the L, 0.2 * sqrt(2) from the corner
  // The clearance agrees: distance to the nearest edge.
  EXPECT_NEAR(space.clearance({1.5, 1.5}), 1.5, 1e-12);
  EXPECT_NEAR(space.clearance({2.8, 2.8}), std::sqrt(0.08), 1e-12);
}

TEST(FreeSpace, ObstaclesBlockUnlessBelowStepOrAboveBody) {
  RoomGeometry room = rectangle_room();
  room.obstacles.push_back(square_obstacle(1.0, 1.5, 0.5));                // table
  room.obstacles.push_back(square_obstacle(3.0, 1.0, 0.3, 0.0, 0.01));     // rug
  room.obstacles.push_back(square_obstacle(3.0, 2.3, 0.2, 1.9, 2.2));      // wall shelf
  AgentBody body;
  body.radius_m = 0.25;  // binary fractions: the touching case below is exact
  const FreeSpace space(room, body);
  EXPECT_FALSE(space.is_free({1.0, 1.5}));               // inside the table
  EXPECT_TRUE(space.is_free({1.75, 1.5}));               // exactly 0.25 from its edge
  EXPECT_FALSE(space.is_free({std::nextafter(1.75, 0.0), 1.5}));
  EXPECT_TRUE(space.is_free({3.0, 1.0}));                // on the rug
  EXPECT_TRUE(space.is_free({3.0, 2.3}));                // under the shelf
  EXPECT_NEAR(space.clearance({1.0, 1.5}), -0.5, 1e-12);
}

TEST(FreeSpace, SweepDoesNotTunnelThroughAThinLeg) {
  RoomGeometry room = rectangle_room();
  room.obstacles.push_back(square_obstacle(2.0, 1.5, 0.02));  // 4 cm table leg
  const FreeSpace space(room);
  const Eigen::Vector2d from(2.0 - 0.125, 1.5 + 0.21), to(2.0 + 0.125, 1.5 + 0.21);
  ASSERT_TRUE(space.is_free(from));
  ASSERT_TRUE(space.is_free(to));
  EXPECT_FALSE(space.is_free({2.0, 1.5 + 0.21}));  // the midpoint grazes the leg
  EXPECT_FALSE(space.is_move_free(from, to));
  // Further away the same move is free.
  EXPECT_TRUE(space.is_move_free({1.875, 1.5 + 0.3}, {2.125, 1.5 + 0.3}));
}

TEST(FreeSpace, FreeMovesKeepEveryIntermediateDiscFree) {
  RoomGeometry room = l_room();
  std::mt19937_64 rng(123);
  std::uniform_real_distribution<double> coord(0.0, 6.0), angle(0.0, 6.283185307179586);
  for (int i = 0; i < 12; ++i) {
    room.obstacles.push_back(square_obstacle(coord(rng), coord(rng), 0.05 + 0.1 * (i % 4)));
  }
  const FreeSpace space(room);
  int free_moves = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d from(coord(rng), coord(rng));
    const double a = angle(rng);
    const Eigen::Vector2d to = from + 0.25 * Eigen::Vector2d(std::cos(a), std::sin(a));
    if (!space.is_move_free(from, to)) continue;
    ++free_moves;
    for (int s = 0; s <= 50; ++s) {
      ASSERT_TRUE(space.is_free(from + (to - from) * (s / 50.0))) << "move " << i;
    }
  }
  EXPECT_GT(free_moves, 1000);
}

TEST(FreeSpace, BadInputNamesTheField) {
  RoomGeometry bowtie;
  bowtie.floor = {{0, 0}, {2, 2}, {2, 0}, {0, 2}};
  try {
    FreeSpace space(bowtie);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "room floor: polygon is not simple (edges cross)");
  }
  RoomGeometry nan_room = rectangle_room();
  nan_room.floor[1].y() = std::nan("");
  try {
    FreeSpace space(nan_room);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "room floor vertex 1.z must be finite with |value| < 1e4 m, got nan");
  }
  AgentBody body;
  body.radius_m = 0.0;
  try {
    FreeSpace space(rectangle_room(), body);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "agent body: radius_m must be finite and > 0, got 0");
  }
  RoomGeometry two = rectangle_room();
  two.floor.resize(2);
  EXPECT_THROW(FreeSpace{two}, InputError);
}

}  // namespace
}  // namespace aos::geometry
