#pragma once
// Procedural living rooms (docs/simulator.md, "Rooms and objects").
//
// A room number (1-30) fixes the base room: floor shape, wall height, door and window,
// furniture inventory. A sample seed then varies appearance, layout and object positions.
// The target category decides which single object of that category the scene holds.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/oriented_box.h"
#include "geometry/room.h"
#include "src/sim/lighting.h"
#include "src/sim/render_mesh.h"
#include "src/sim/world.h"

namespace aos::sim {

enum class Category : std::uint8_t {
  // Structure.
  kFloor, kWall, kCeiling, kDoor, kWindow,
  // Furniture.
  kSofa, kArmchair, kCoffeeTable, kSideTable, kTVStand, kTelevision, kBookshelf,
  kDiningTable, kChair, kCabinet, kFloorLamp, kRug,
  // The six target categories of the paper.
  kBox, kNewspaper, kGarbageCan, kWateringCan, kHousePlant, kStatue,
  // Distractors.
  kBook, kVase, kBowl, kLaptop, kRemoteControl, kPillow, kTableLamp, kCandle, kMug,
  kPictureFrame, kClock, kPlate,
  // World 2's lookalikes of the targets (docs/simulator.md, "World 2"), after world 1's
  // categories so that their numbers are unchanged.
  kFigurine, kJug, kKettle, kBin, kMagazine, kCrate, kFlowerPot,
};

inline constexpr int kCategoryCount = static_cast<int>(Category::kFlowerPot) + 1;
/// The categories of world 1 (its shape recipes are pinned byte for byte).
inline constexpr int kWorld1CategoryCount = static_cast<int>(Category::kPlate) + 1;

/// "Sofa", "GarbageCan", ... (the paper's spelling for targets).
std::string_view category_name(Category c);
/// The target category named `name` (exact, case-sensitive), or nullopt.
std::optional<Category> target_category(std::string_view name);
bool is_target(Category c);
/// The six target categories in the paper's order.
const std::vector<Category>& target_categories();

inline constexpr int kRoomCount = 30;

struct SceneSpec {
  int room = 1;            ///< 1..30.
  std::uint64_t seed = 0;  ///< Appearance, layout and positions.
  Category target = Category::kBox;
  WorldOptions world;  ///< World 1 unless the benchmark says otherwise.

  SceneSpec() = default;
  SceneSpec(int room_, std::uint64_t seed_, Category target_, WorldOptions world_ = {})
      : room(room_), seed(seed_), target(target_), world(world_) {}
};

struct SceneObject {
  std::uint16_t instance_id = 0;  ///< Unique in the scene, >= 1; 0 means "nothing".
  Category category = Category::kFloor;
  geometry::OrientedBox box;      ///< Ground-truth oriented box (yaw about +y).
  double yaw_rad = 0.0;
  std::vector<geometry::OrientedBox> parts;  ///< Collision boxes of the parts.
  std::uint16_t support = 0;  ///< Instance it rests on (0: floor or not applicable).
};

struct Scene {
  SceneSpec spec;
  std::uint16_t target_instance = 0;
  geometry::RoomGeometry room;       ///< Floor polygon, wall height, blocking obstacles.
  std::vector<std::array<double, 4>> floor_rects;  ///< Convex floor pieces: x0, z0, x1, z1.
  std::vector<SceneObject> objects;  ///< Everything, structure included.
  RenderMesh mesh;
  /// World 2: the lights the mesh was baked with (docs/simulator.md, "World 2").
  LightRig lights;

  const SceneObject& object(std::uint16_t instance_id) const;  ///< @throws std::out_of_range
};

/// Builds the scene for `spec`; deterministic in (room, seed, target).
/// @throws InputError for a room outside 1..30 or a non-target category.
Scene generate_scene(const SceneSpec& spec);

}  // namespace aos::sim
