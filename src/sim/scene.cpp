// Procedural living rooms: base rooms from the room number, layout and objects from the
// sample seed. See docs/simulator.md for the rules.
#include "src/sim/scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "src/common/error.h"
#include "src/common/random.h"
#include "src/sim/mesh_builder.h"
#include "src/sim/shapes.h"

namespace aos::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
using C3 = Eigen::Vector3f;

// ---------------------------------------------------------------------------------------
// 2D helpers on the floor plan (x, z).

struct Footprint {
  V2 c;
  double hx = 0, hz = 0;  // half extents along the object's local x and z
  double yaw = 0;
  V2 axis_x() const { return {std::cos(yaw), -std::sin(yaw)}; }  // R_y(yaw) * e_x in (x, z)
  V2 axis_z() const { return {std::sin(yaw), std::cos(yaw)}; }
  std::array<V2, 4> corners() const {
    const V2 ax = axis_x() * hx, az = axis_z() * hz;
    return {c - ax - az, c + ax - az, c + ax + az, c - ax + az};
  }
};

bool overlap(const Footprint& a, const Footprint& b, double clearance) {
  const std::array<V2, 4> axes = {a.axis_x(), a.axis_z(), b.axis_x(), b.axis_z()};
  for (const V2& n : axes) {
    const double ra = a.hx * std::abs(a.axis_x().dot(n)) + a.hz * std::abs(a.axis_z().dot(n));
    const double rb = b.hx * std::abs(b.axis_x().dot(n)) + b.hz * std::abs(b.axis_z().dot(n));
    if (std::abs((b.c - a.c).dot(n)) >= ra + rb + clearance) return false;
  }
  return true;
}

bool point_in_polygon(const V2& p, const std::vector<V2>& poly) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
        p.x() < (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) + poly[i].x()) {
      inside = !inside;
    }
  }
  return inside;
}

// True if the footprint grown by `margin` lies inside the floor polygon.
bool inside_floor(const Footprint& f, const std::vector<V2>& floor, double margin) {
  Footprint grown = f;
  grown.hx += margin, grown.hz += margin;
  for (const V2& c : grown.corners()) {
    if (!point_in_polygon(c, floor)) return false;
  }
  // A reflex floor vertex inside the rectangle means the rectangle crosses the notch.
  for (const V2& v : floor) {
    const V2 d = v - grown.c;
    if (std::abs(d.dot(grown.axis_x())) < grown.hx && std::abs(d.dot(grown.axis_z())) < grown.hz) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// Base rooms.

struct BaseRoom {
  std::vector<V2> floor;                 // counter-clockwise
  std::vector<std::array<double, 4>> floor_rects;  // x0, z0, x1, z1 covering the floor
  double wall_height = 2.6;
  int door_edge = 0, window_edge = 1;
  double door_t = 0.5, window_t = 0.5;   // position along the edge, 0..1
  int armchairs = 1, side_tables = 1, bookshelves = 1, cabinets = 1, floor_lamps = 1;
  bool dining = false;
  int chairs = 0;
  double furniture_scale = 1.0;
  Surface wall_surface, floor_surface, ceiling_surface;
};

double polygon_area(const std::vector<V2>& p) {
  double a = 0;
  for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) a += p[j].x() * p[i].y() - p[i].x() * p[j].y();
  return 0.5 * a;
}

BaseRoom make_base_room(int room) {
  Random rng(mix_seed(0xA05B05E, static_cast<std::uint64_t>(room)));
  BaseRoom base;
  const bool l_shape = room % 3 == 0;
  while (true) {
    if (!l_shape) {
      const double w = rng.uniform(4.5, 9.5), d = rng.uniform(4.0, 8.0);
      base.floor = {{0, 0}, {w, 0}, {w, d}, {0, d}};
      base.floor_rects = {{0, 0, w, d}};
    } else {
      const double w = rng.uniform(6.0, 10.0), d = rng.uniform(5.0, 9.0);
      const double cw = w * rng.uniform(0.3, 0.45), cd = d * rng.uniform(0.3, 0.45);
      // Outline z grows "down" the plan; the notch is the (w - cw .. w, d - cd .. d) corner.
      base.floor = {{0, 0}, {w, 0}, {w, d - cd}, {w - cw, d - cd}, {w - cw, d}, {0, d}};
      base.floor_rects = {{0, 0, w, d - cd}, {0, d - cd, w - cw, d}};
    }
    const double area = polygon_area(base.floor);
    if (area >= 20.0 && area <= 70.0) break;
  }
  base.wall_height = rng.uniform(2.4, 3.0);
  const int edges = static_cast<int>(base.floor.size());
  base.door_edge = rng.index(edges);
  base.window_edge = (base.door_edge + 1 + rng.index(edges - 1)) % edges;
  base.door_t = rng.uniform(0.25, 0.75);
  base.window_t = rng.uniform(0.3, 0.7);
  const double area = polygon_area(base.floor);
  base.armchairs = 1 + rng.index(2);
  base.side_tables = rng.index(3);
  base.bookshelves = 1 + rng.index(2);
  base.cabinets = rng.index(3);
  base.floor_lamps = rng.index(3);
  base.dining = area > 30.0 && rng.chance(0.65);
  base.chairs = 2 + rng.index(3);
  base.furniture_scale = rng.uniform(0.9, 1.1);
  return base;
}

// ---------------------------------------------------------------------------------------
// The generator.

enum class SupportKind { kFloor, kTable, kShelf, kSeat, kTop };

struct Slot {
  std::uint16_t instance = 0;
  SupportKind kind = SupportKind::kTable;
  V3 center;  // y = height of the surface
  double yaw = 0, hx = 0, hz = 0, clearance = 10;
  std::vector<Footprint> occupied;
};

class Generator {
 public:
  explicit Generator(const SceneSpec& spec)
      : spec_(spec), base_(make_base_room(spec.room)),
        rng_(mix_seed(mix_seed(static_cast<std::uint64_t>(spec.room), spec.seed),
                      static_cast<std::uint64_t>(spec.target))),
        world2_(spec.world.world >= 2),
        // World 2 draws its additions from a stream of its own, so that the furniture of a
        // world-2 scene is the world-1 scene's.
        world_rng_(mix_seed(mix_seed(mix_seed(static_cast<std::uint64_t>(spec.room), spec.seed),
                                     static_cast<std::uint64_t>(spec.target)),
                            0x3021D2)) {}

  Scene run();

 private:
  std::uint16_t next_id() { return next_instance_++; }
  std::uint16_t add_object(Category c, const Shape& shape, const V3& position, double yaw,
                           std::uint16_t support, bool blocks);
  void build_structure();
  bool place_furniture(Category c, const Shape& shape, const Footprint& f, std::uint16_t* id = nullptr);
  bool place_against_wall(Category c, std::uint16_t* id = nullptr, Footprint* where = nullptr);
  bool place_free(Category c, int attempts);
  void place_living_group();
  void place_dining_group();
  bool place_small(Category c, bool is_target);
  // The checks and the placement of a small object whose footprint f is drawn: on the
  // floor, or inside slot `slot`. Nothing random happens here.
  bool put_on_floor(Category c, const Shape& shape, const Eigen::AlignedBox3d& b, const Footprint& f, bool is_target);
  bool put_on_slot(Category c, const Shape& shape, const Eigen::AlignedBox3d& b, Slot& slot, const Footprint& f,
                   bool is_target);
  // World 2.
  void place_world2_distractors();
  void place_occluder();
  void light_and_bake();
  void add_supports(std::uint16_t id, const Shape& shape, const V3& position, double yaw, SupportKind kind);
  Footprint footprint_of(const Shape& shape, const V2& c, double yaw) const;
  /// The same from the shape's local bounds, when the caller has them already.
  static Footprint footprint_of(const Eigen::AlignedBox3d& local_bounds, const V2& c, double yaw);
  // A point uniform in [x0, x1) x [z0, z1). Every random number is drawn in a statement of
  // its own: C++ leaves the order of a call's arguments unspecified, and the shipped scenes
  // were made by gcc, which evaluates them right to left; so z is drawn first, as it was
  // when both were arguments of one call (test Scene.SameBytesAsTheShippedBenchmarksScenes).
  V2 uniform_point(double x0, double z0, double x1, double z1) {
    const double z = rng_.uniform(z0, z1);
    return V2(rng_.uniform(x0, x1), z);
  }

  SceneSpec spec_;
  BaseRoom base_;
  Random rng_;
  bool world2_ = false;
  Random world_rng_;
  double target_scale_ = 1.0;  // world 2: the target's size factor
  int target_slot_ = -1;       // the slot the target stands in; -1: the floor
  WindowOpening window_;
  Scene scene_;
  std::uint16_t next_instance_ = 1;
  std::vector<Footprint> furniture_;  // blocking footprints placed so far
  std::vector<Slot> slots_;
  Slot floor_slot_;
};

Footprint Generator::footprint_of(const Shape& shape, const V2& c, double yaw) const {
  return footprint_of(local_bounds(shape), c, yaw);
}

Footprint Generator::footprint_of(const Eigen::AlignedBox3d& b, const V2& c, double yaw) {
  Footprint f;
  f.yaw = yaw;
  f.hx = b.sizes().x() / 2;
  f.hz = b.sizes().z() / 2;
  // The local bounds may be off-centre: shift the footprint centre accordingly.
  const V2 offset = f.axis_x() * b.center().x() + f.axis_z() * b.center().z();
  f.c = c + offset;
  return f;
}

std::uint16_t Generator::add_object(Category c, const Shape& shape, const V3& position, double yaw,
                                    std::uint16_t support, bool blocks) {
  const std::uint16_t id = next_id();
  MeshBuilder builder(scene_.mesh, id, position, yaw);
  SceneObject object;
  object.instance_id = id;
  object.category = c;
  object.yaw_rad = yaw;
  object.support = support;
  object.box = emit(shape, builder);
  object.parts = builder.parts();
  if (blocks) {
    for (const auto& part : object.parts) scene_.room.obstacles.push_back(geometry::obstacle_from_box(part, id));
  }
  scene_.objects.push_back(std::move(object));
  return id;
}

void Generator::build_structure() {
  Random look(mix_seed(rng_.next(), 17));
  static const std::array<C3, 5> kWallColours = {C3(0.9f, 0.88f, 0.82f), C3(0.78f, 0.82f, 0.86f),
                                                 C3(0.86f, 0.8f, 0.7f), C3(0.7f, 0.78f, 0.7f),
                                                 C3(0.92f, 0.9f, 0.9f)};
  const C3 wall_base = kWallColours[look.index(5)];
  Surface wall = random_surface(look, wall_base, 0.08f, look.chance(0.3));
  if (wall.pattern != Pattern::kSolid) wall.color_b = wall.color_a * 0.92f;
  Surface floor = random_surface(look, C3(0.55f, 0.4f, 0.28f), 0.15f, false);
  floor.pattern = look.chance(0.6) ? Pattern::kStripes : Pattern::kChecker;
  floor.period_m = static_cast<float>(floor.pattern == Pattern::kStripes ? look.uniform(0.1, 0.25) : look.uniform(0.3, 0.6));
  floor.color_b = floor.color_a * 0.82f;
  const Surface ceiling = random_surface(look, C3(0.95f, 0.95f, 0.93f), 0.03f, false);
  const double h = base_.wall_height;

  auto add_structure = [&](Category c, const std::function<void(MeshBuilder&)>& draw) {
    const std::uint16_t id = next_id();
    MeshBuilder b(scene_.mesh, id, V3::Zero(), 0.0);
    draw(b);
    SceneObject o;
    o.instance_id = id;
    o.category = c;
    o.box = b.finish();
    o.parts = b.parts();
    scene_.objects.push_back(std::move(o));
    return id;
  };
  add_structure(Category::kFloor, [&](MeshBuilder& b) {
    for (const auto& r : base_.floor_rects) {
      b.box(V3((r[0] + r[2]) / 2, -0.05, (r[1] + r[3]) / 2), V3(r[2] - r[0], 0.1, r[3] - r[1]), floor);
    }
  });
  // World 2: no shadow falls on the ceiling, so its light is baked on a coarse grid (the
  // lamp's falloff), which saves a third of the structure's triangles.
  const float cell = scene_.mesh.bake_cell_m;
  if (cell > 0.0f) scene_.mesh.bake_cell_m = std::max(cell, 2.0f);
  add_structure(Category::kCeiling, [&](MeshBuilder& b) {
    for (const auto& r : base_.floor_rects) {
      b.box(V3((r[0] + r[2]) / 2, h + 0.05, (r[1] + r[3]) / 2), V3(r[2] - r[0], 0.1, r[3] - r[1]), ceiling);
    }
  });
  scene_.mesh.bake_cell_m = cell;
  const auto& poly = base_.floor;
  const int n = static_cast<int>(poly.size());
  for (int e = 0; e < n; ++e) {
    const V2 a = poly[e], b = poly[(e + 1) % n];
    const V2 dir = (b - a).normalized();
    const V2 inward(-dir.y(), dir.x());  // counter-clockwise polygon: left is inside
    const double len = (b - a).norm();
    const double yaw = std::atan2(inward.x(), inward.y());  // local +z faces into the room
    const V2 mid = 0.5 * (a + b) - inward * 0.05;
    add_structure(Category::kWall, [&](MeshBuilder& builder) {
      const geometry::OrientedBox wall_box{V3(mid.x(), h / 2, mid.y()), V3(len + 0.1, h, 0.1), geometry::yaw_rotation(yaw)};
      builder.box(wall_box.center, wall_box.size, wall, yaw);
    });
    if (e == base_.door_edge || e == base_.window_edge) {
      const bool door = e == base_.door_edge;
      const double w = door ? 0.9 : std::min(1.4, len * 0.4), hh = door ? 2.05 : 1.1;
      const double y0 = door ? 0.0 : 0.9;
      const double t = door ? base_.door_t : base_.window_t;
      const V2 along = a + dir * std::clamp(t * len, w / 2 + 0.1, len - w / 2 - 0.1);
      const V2 centre = along + inward * 0.015;
      Surface s = door ? random_surface(look, C3(0.45f, 0.3f, 0.18f), 0.08f, false)
                       : random_surface(look, C3(0.65f, 0.8f, 0.95f), 0.04f, false);
      if (!door) s.pattern = Pattern::kGrid, s.period_m = 0.35f, s.color_b = C3(0.9f, 0.9f, 0.9f);
      add_structure(door ? Category::kDoor : Category::kWindow, [&](MeshBuilder& builder) {
        builder.box(V3(centre.x(), y0 + hh / 2, centre.y()), V3(w, hh, 0.03), s, yaw);
      });
      if (!door) {
        window_.centre = Eigen::Vector3f(static_cast<float>(along.x()), static_cast<float>(y0 + hh / 2),
                                         static_cast<float>(along.y()));
        window_.inward = Eigen::Vector3f(static_cast<float>(inward.x()), 0.0f, static_cast<float>(inward.y()));
        window_.along = Eigen::Vector3f(static_cast<float>(dir.x()), 0.0f, static_cast<float>(dir.y()));
        window_.half_width = static_cast<float>(w / 2), window_.half_height = static_cast<float>(hh / 2);
      }
    }
  }
  scene_.room.floor = base_.floor;
  scene_.room.wall_height_m = h;
  scene_.floor_rects = base_.floor_rects;
}

bool Generator::place_furniture(Category c, const Shape& shape, const Footprint& f, std::uint16_t* id) {
  if (!inside_floor(f, base_.floor, 0.02)) return false;
  for (const Footprint& other : furniture_) {
    if (overlap(f, other, 0.05)) return false;
  }
  furniture_.push_back(f);
  // Undo the footprint's centre shift to get the object's origin.
  const Eigen::AlignedBox3d b = local_bounds(shape);
  const V2 origin = f.c - f.axis_x() * b.center().x() - f.axis_z() * b.center().z();
  const std::uint16_t new_id = add_object(c, shape, V3(origin.x(), 0, origin.y()), f.yaw, 0, c != Category::kRug);
  SupportKind kind = SupportKind::kTable;
  if (c == Category::kBookshelf) kind = SupportKind::kShelf;
  if (c == Category::kSofa || c == Category::kArmchair) kind = SupportKind::kSeat;
  if (c == Category::kCabinet || c == Category::kTVStand) kind = SupportKind::kTop;
  add_supports(new_id, shape, V3(origin.x(), 0, origin.y()), f.yaw, kind);
  if (id != nullptr) *id = new_id;
  return true;
}

void Generator::add_supports(std::uint16_t id, const Shape& shape, const V3& position, double yaw, SupportKind kind) {
  const Eigen::Matrix3d R = geometry::yaw_rotation(yaw);
  for (const Shape::Support& s : shape.supports) {
    Slot slot;
    slot.instance = id;
    slot.kind = kind;
    slot.center = R * s.center + position;
    slot.yaw = yaw, slot.hx = s.half_x, slot.hz = s.half_z, slot.clearance = s.clearance;
    slots_.push_back(slot);
  }
}

bool Generator::place_against_wall(Category c, std::uint16_t* id, Footprint* where) {
  const auto& poly = base_.floor;
  const int n = static_cast<int>(poly.size());
  for (int attempt = 0; attempt < 30; ++attempt) {
    const Shape shape = make_shape(c, rng_, base_.furniture_scale);
    const Eigen::AlignedBox3d b = local_bounds(shape);
    const int e = rng_.index(n);
    const V2 a = poly[e], bb = poly[(e + 1) % n];
    const double len = (bb - a).norm();
    const double width = b.sizes().x(), depth = b.sizes().z();
    if (len < width + 0.3) continue;
    const V2 dir = (bb - a) / len, inward(-dir.y(), dir.x());
    const double t = rng_.uniform(width / 2 + 0.1, len - width / 2 - 0.1);
    Footprint f;
    f.yaw = std::atan2(inward.x(), inward.y());
    f.hx = width / 2, f.hz = depth / 2;
    f.c = a + dir * t + inward * (depth / 2 + 0.03);
    // Keep the door free.
    if (e == base_.door_edge && std::abs(t - std::clamp(base_.door_t * len, 0.55, len - 0.55)) < width / 2 + 0.7) continue;
    if (place_furniture(c, shape, f, id)) {
      if (where != nullptr) *where = f;
      return true;
    }
  }
  return false;
}

bool Generator::place_free(Category c, int attempts) {
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(base_.floor);
  const double x0 = plan.min().x(), z0 = plan.min().y(), x1 = plan.max().x(), z1 = plan.max().y();
  for (int i = 0; i < attempts; ++i) {
    const Shape shape = make_shape(c, rng_, base_.furniture_scale);
    const double yaw = rng_.index(8) * kPi / 4;
    const Footprint f = footprint_of(shape, uniform_point(x0, z0, x1, z1), yaw);
    if (place_furniture(c, shape, f)) return true;
  }
  return false;
}

const Category kDistractors[] = {
    Category::kBook, Category::kVase, Category::kBowl, Category::kLaptop, Category::kRemoteControl,
    Category::kPillow, Category::kTableLamp, Category::kCandle, Category::kMug, Category::kPictureFrame,
    Category::kClock, Category::kPlate};

void Generator::place_living_group() {
  // TV stand against a wall, TV on it, sofa facing it across a coffee table, rug under the
  // table, armchairs beside the table facing it, side tables by the sofa.
  for (int attempt = 0; attempt < 20; ++attempt) {
    std::uint16_t stand_id = 0;
    Footprint stand;
    const size_t objects_before = scene_.objects.size(), furniture_before = furniture_.size(),
                 slots_before = slots_.size(), obstacles_before = scene_.room.obstacles.size();
    const size_t tris_before = scene_.mesh.triangles.size(), verts_before = scene_.mesh.positions.size(),
                 render_before = scene_.mesh.objects.size();
    const std::uint16_t id_before = next_instance_;
    auto rollback = [&] {
      scene_.objects.resize(objects_before);
      furniture_.resize(furniture_before);
      slots_.resize(slots_before);
      scene_.room.obstacles.resize(obstacles_before);
      scene_.mesh.triangles.resize(tris_before);
      scene_.mesh.positions.resize(verts_before);
      scene_.mesh.pattern_uv.resize(verts_before);
      scene_.mesh.objects.resize(render_before);
      next_instance_ = id_before;
    };
    if (!place_against_wall(Category::kTVStand, &stand_id, &stand)) continue;
    const size_t stand_slot = slots_.size() - 1;  // the stand's top
    const V2 facing = stand.axis_z();
    const Shape sofa = make_shape(Category::kSofa, rng_, base_.furniture_scale);
    const double distance = rng_.uniform(2.3, 3.4);
    const Footprint sofa_f = footprint_of(sofa, stand.c + facing * distance, stand.yaw + kPi);
    if (!place_furniture(Category::kSofa, sofa, sofa_f)) {
      rollback();
      continue;
    }
    // Television on the stand, centred, facing the room.
    const Shape tv = make_shape(Category::kTelevision, rng_);
    const V3 tv_pos = slots_[stand_slot].center - V3(facing.x(), 0, facing.y()) * 0.05;
    add_object(Category::kTelevision, tv, tv_pos, stand.yaw, stand_id, false);
    slots_[stand_slot].occupied.push_back(footprint_of(tv, V2(tv_pos.x(), tv_pos.z()), stand.yaw));
    const V2 middle = stand.c + facing * (distance * rng_.uniform(0.48, 0.56));
    const Shape rug = make_shape(Category::kRug, rng_, base_.furniture_scale);
    const Footprint rug_f = footprint_of(rug, middle, stand.yaw);
    if (inside_floor(rug_f, base_.floor, 0.05)) {
      add_object(Category::kRug, rug, V3(rug_f.c.x(), 0, rug_f.c.y()), stand.yaw, 0, false);
    }
    const Shape coffee = make_shape(Category::kCoffeeTable, rng_, base_.furniture_scale);
    place_furniture(Category::kCoffeeTable, coffee, footprint_of(coffee, middle, stand.yaw));
    const V2 side = stand.axis_x();
    for (int i = 0; i < base_.armchairs; ++i) {
      const double s = (i == 0 ? 1.0 : -1.0) * (rng_.chance(0.5) ? 1.0 : -1.0);
      const Shape chair = make_shape(Category::kArmchair, rng_);
      const V2 at = middle + side * s * rng_.uniform(1.25, 1.6);
      // Face the coffee table: local +z points from the armchair to the table.
      const V2 to_table = (middle - at).normalized();
      place_furniture(Category::kArmchair, chair, footprint_of(chair, at, std::atan2(to_table.x(), to_table.y())));
    }
    for (int i = 0; i < base_.side_tables; ++i) {
      const Shape st = make_shape(Category::kSideTable, rng_);
      const double s = i == 0 ? 1.0 : -1.0;
      const V2 at = sofa_f.c + sofa_f.axis_x() * s * (sofa_f.hx + 0.4);
      place_furniture(Category::kSideTable, st, footprint_of(st, at, sofa_f.yaw));
    }
    return;
  }
}

void Generator::place_dining_group() {
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(base_.floor);
  const double x0 = plan.min().x(), z0 = plan.min().y(), x1 = plan.max().x(), z1 = plan.max().y();
  for (int attempt = 0; attempt < 40; ++attempt) {
    const Shape table = make_shape(Category::kDiningTable, rng_, base_.furniture_scale);
    const double yaw = rng_.index(2) * kPi / 2;
    const Footprint f = footprint_of(table, uniform_point(x0, z0, x1, z1), yaw);
    Footprint with_chairs = f;
    with_chairs.hx += 0.55, with_chairs.hz += 0.55;  // room for chairs and to walk
    bool clear = inside_floor(with_chairs, base_.floor, 0.0);
    for (const Footprint& other : furniture_) clear = clear && !overlap(with_chairs, other, 0.05);
    if (!clear || !place_furniture(Category::kDiningTable, table, f)) continue;
    const std::array<std::pair<V2, double>, 4> seats = {
        std::pair{f.c + f.axis_z() * (f.hz + 0.32), f.yaw + kPi}, std::pair{f.c - f.axis_z() * (f.hz + 0.32), f.yaw},
        std::pair{f.c + f.axis_x() * (f.hx + 0.32), f.yaw - kPi / 2}, std::pair{f.c - f.axis_x() * (f.hx + 0.32), f.yaw + kPi / 2}};
    for (int i = 0; i < base_.chairs && i < 4; ++i) {
      const Shape chair = make_shape(Category::kChair, rng_);
      // A chair's local +z (its front) faces the table.
      place_furniture(Category::kChair, chair, footprint_of(chair, seats[i].first, seats[i].second));
    }
    return;
  }
}

bool Generator::place_small(Category c, bool is_target) {
  // Preferred supports per category: weights for floor, table, shelf, seat, top.
  std::array<double, 5> w = {0.2, 0.35, 0.25, 0.05, 0.15};
  switch (c) {
    case Category::kBox: w = {0.35, 0.25, 0.2, 0.0, 0.2}; break;
    case Category::kNewspaper: w = {0.15, 0.45, 0.0, 0.25, 0.15}; break;
    case Category::kGarbageCan: w = {1, 0, 0, 0, 0}; break;
    case Category::kWateringCan: w = {0.45, 0.2, 0.1, 0.0, 0.25}; break;
    case Category::kHousePlant: w = {0.4, 0.2, 0.1, 0.0, 0.3}; break;
    case Category::kStatue: w = {0.2, 0.2, 0.3, 0.0, 0.3}; break;
    case Category::kPillow: w = {0.05, 0.0, 0.0, 0.95, 0.0}; break;
    case Category::kBook: w = {0.0, 0.3, 0.6, 0.05, 0.05}; break;
    case Category::kTableLamp: w = {0.0, 0.6, 0.0, 0.0, 0.4}; break;
    // World 2's lookalikes stand where their targets do.
    case Category::kBin: w = {0.85, 0.0, 0.0, 0.0, 0.15}; break;
    case Category::kCrate: w = {0.4, 0.2, 0.2, 0.0, 0.2}; break;
    case Category::kMagazine: w = {0.1, 0.5, 0.1, 0.2, 0.1}; break;
    case Category::kFlowerPot: w = {0.0, 0.4, 0.2, 0.0, 0.4}; break;
    default: break;
  }
  const double total = w[0] + w[1] + w[2] + w[3] + w[4];
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(base_.floor);
  const double x0 = plan.min().x(), z0 = plan.min().y(), x1 = plan.max().x(), z1 = plan.max().y();
  for (int attempt = 0; attempt < (is_target ? 400 : 40); ++attempt) {
    double pick = rng_.uniform(0, total);
    int kind = 0;
    while (kind < 4 && pick >= w[kind]) pick -= w[kind++];
    const bool on_floor = kind == 0;
    // Plants and statues standing on the floor are the large variants.
    const bool large = on_floor && (c == Category::kHousePlant || c == Category::kStatue);
    Shape shape = make_shape(c, rng_, large ? 2.0 : 1.0);
    if (is_target && target_scale_ != 1.0) scale_shape(shape, target_scale_);
    const Eigen::AlignedBox3d b = local_bounds(shape);
    const double yaw = rng_.uniform(-kPi, kPi);
    if (on_floor) {
      const Footprint f = footprint_of(b, uniform_point(x0, z0, x1, z1), yaw);
      if (!put_on_floor(c, shape, b, f, is_target)) continue;
      return true;
    }
    const SupportKind want = static_cast<SupportKind>(kind);
    std::vector<int> candidates;
    for (int i = 0; i < static_cast<int>(slots_.size()); ++i) {
      if (slots_[i].kind == want) candidates.push_back(i);
    }
    if (candidates.empty()) continue;
    const int slot_index = candidates[rng_.index(static_cast<int>(candidates.size()))];
    Slot& slot = slots_[slot_index];
    if (b.sizes().y() > slot.clearance) continue;
    // A position inside the slot rectangle, in the slot's frame.
    Footprint slot_f{V2(slot.center.x(), slot.center.z()), slot.hx, slot.hz, slot.yaw};
    const double along_z = rng_.uniform(-slot.hz, slot.hz), along_x = rng_.uniform(-slot.hx, slot.hx);
    const V2 at = slot_f.c + slot_f.axis_x() * along_x + slot_f.axis_z() * along_z;
    if (!put_on_slot(c, shape, b, slot, footprint_of(b, at, yaw), is_target)) continue;
    if (is_target) target_slot_ = slot_index;
    return true;
  }
  return false;
}

bool Generator::put_on_floor(Category c, const Shape& shape, const Eigen::AlignedBox3d& b, const Footprint& f,
                             bool is_target) {
  if (!inside_floor(f, base_.floor, 0.03)) return false;
  bool clear = true;
  for (const Footprint& other : furniture_) clear = clear && !overlap(f, other, 0.05);
  for (const Footprint& other : floor_slot_.occupied) clear = clear && !overlap(f, other, 0.05);
  if (!clear) return false;
  floor_slot_.occupied.push_back(f);
  furniture_.push_back(f);  // later furniture-free checks see it too
  const V2 origin = f.c - f.axis_x() * b.center().x() - f.axis_z() * b.center().z();
  // Rest the lowest point of the shape on the floor.
  const std::uint16_t id = add_object(c, shape, V3(origin.x(), -b.min().y(), origin.y()), f.yaw, 0, true);
  if (is_target) scene_.target_instance = id;
  return true;
}

bool Generator::put_on_slot(Category c, const Shape& shape, const Eigen::AlignedBox3d& b, Slot& slot,
                            const Footprint& f, bool is_target) {
  if (b.sizes().y() > slot.clearance) return false;
  const Footprint slot_f{V2(slot.center.x(), slot.center.z()), slot.hx, slot.hz, slot.yaw};
  bool inside = true;
  for (const V2& corner : f.corners()) {
    const V2 d = corner - slot_f.c;
    inside = inside && std::abs(d.dot(slot_f.axis_x())) <= slot.hx && std::abs(d.dot(slot_f.axis_z())) <= slot.hz;
  }
  if (!inside) return false;
  bool clear = true;
  for (const Footprint& other : slot.occupied) clear = clear && !overlap(f, other, 0.02);
  if (!clear) return false;
  slot.occupied.push_back(f);
  const V2 origin = f.c - f.axis_x() * b.center().x() - f.axis_z() * b.center().z();
  const std::uint16_t id =
      add_object(c, shape, V3(origin.x(), slot.center.y() - b.min().y(), origin.y()), f.yaw, slot.instance, false);
  if (is_target) scene_.target_instance = id;
  return true;
}

// ---------------------------------------------------------------------------------------
// World 2: more clutter with lookalikes, an occluder beside the target, light and shadows.

// The lookalikes of each target category (after the paper's order of targets).
const std::vector<Category>& lookalikes_of(Category target) {
  static const std::vector<Category> kBox = {Category::kCrate}, kNewspaper = {Category::kMagazine, Category::kBook},
                                     kGarbageCan = {Category::kBin}, kWateringCan = {Category::kJug, Category::kKettle},
                                     kHousePlant = {Category::kFlowerPot, Category::kVase},
                                     kStatue = {Category::kFigurine, Category::kVase};
  switch (target) {
    case Category::kBox: return kBox;
    case Category::kNewspaper: return kNewspaper;
    case Category::kGarbageCan: return kGarbageCan;
    case Category::kWateringCan: return kWateringCan;
    case Category::kHousePlant: return kHousePlant;
    default: return kStatue;
  }
}

void Generator::place_world2_distractors() {
  const ClutterOptions& clutter = spec_.world.clutter;
  const int count = clutter.distractors_min + world_rng_.index(clutter.distractors_max - clutter.distractors_min + 1);
  const auto& targets = target_categories();
  for (int i = 0; i < count; ++i) {
    const double u = world_rng_.uniform();
    Category c;
    if (u < clutter.lookalike_share) {
      // Half of them the target's own lookalikes, the rest any target's.
      const Category of = world_rng_.chance(0.5) ? spec_.target : targets[world_rng_.index(6)];
      const auto& options = lookalikes_of(of);
      c = options[world_rng_.index(static_cast<int>(options.size()))];
    } else if (u < clutter.lookalike_share + clutter.other_target_share) {
      c = targets[world_rng_.index(6)];
      if (c == spec_.target) continue;  // exactly one object of the target category
    } else {
      c = kDistractors[world_rng_.index(12)];
    }
    place_small(c, false);
  }
}

void Generator::place_occluder() {
  const SceneObject& target = scene_.object(scene_.target_instance);
  const V2 at_target(target.box.center.x(), target.box.center.z());
  const double target_radius = 0.5 * std::hypot(target.box.size.x(), target.box.size.z());
  const auto& r = base_.floor_rects.front();  // the room's main rectangle
  const V2 middle((r[0] + r[2]) / 2, (r[1] + r[3]) / 2);
  const V2 towards = middle - at_target;
  const double heading = towards.norm() > 1e-6 ? std::atan2(towards.y(), towards.x()) : 0.0;
  static const Category kOnFloor[] = {Category::kBin, Category::kCrate, Category::kPillow};
  static const Category kOnSupport[] = {Category::kBook, Category::kVase, Category::kPictureFrame, Category::kClock,
                                        Category::kCandle, Category::kMug, Category::kJug, Category::kFigurine};
  for (int attempt = 0; attempt < 30; ++attempt) {
    const Category c = target_slot_ < 0 ? kOnFloor[world_rng_.index(3)] : kOnSupport[world_rng_.index(8)];
    Shape shape = make_shape(c, world_rng_);
    const double height = local_bounds(shape).sizes().y();
    const double share = world_rng_.uniform(0.4, 0.9);
    scale_shape(shape, std::clamp(share * target.box.size.y() / std::max(height, 1e-3), 0.4, 2.5));
    const Eigen::AlignedBox3d b = local_bounds(shape);
    const double angle = heading + world_rng_.uniform(-0.6, 0.6);
    const double distance = target_radius + 0.5 * std::hypot(b.sizes().x(), b.sizes().z()) + world_rng_.uniform(0.02, 0.12);
    const double yaw = world_rng_.uniform(-kPi, kPi);
    const Footprint f = footprint_of(b, at_target + distance * V2(std::cos(angle), std::sin(angle)), yaw);
    const bool placed = target_slot_ < 0 ? put_on_floor(c, shape, b, f, false)
                                         : put_on_slot(c, shape, b, slots_[target_slot_], f, false);
    if (placed) return;
  }
}

// An HSV tint of value 1 (AI2-THOR's RandomizeLighting colour).
C3 tint(double hue, double saturation) {
  const double h6 = 6.0 * (hue - std::floor(hue));
  const int sector = static_cast<int>(h6) % 6;
  const double f = h6 - std::floor(h6);
  const float v = 1.0f, p = static_cast<float>(1 - saturation), q = static_cast<float>(1 - saturation * f),
              t = static_cast<float>(1 - saturation * (1 - f));
  switch (sector) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

void Generator::light_and_bake() {
  const LightingOptions& o = spec_.world.light;
  auto draw_light = [&](double intensity) {
    const double brightness = world_rng_.uniform(o.brightness_min, o.brightness_max);
    const double hue = world_rng_.uniform();
    const double saturation = world_rng_.uniform(o.saturation_min, o.saturation_max);
    return C3(tint(hue, saturation) * static_cast<float>(brightness * intensity));
  };
  LightRig& rig = scene_.lights;
  const auto& r = base_.floor_rects.front();
  rig.ceiling_position = C3(static_cast<float>((r[0] + r[2]) / 2), static_cast<float>(base_.wall_height - 0.2),
                            static_cast<float>((r[1] + r[3]) / 2));
  rig.ceiling_rgb = draw_light(o.ceiling_intensity);
  rig.window = window_;
  // The sun stands 15-45 deg high, within 50 deg of the window's outward normal.
  const double azimuth = std::atan2(-window_.inward.z(), -window_.inward.x()) + world_rng_.uniform(-0.87, 0.87);
  const double elevation = world_rng_.uniform(0.26, 0.79);
  rig.sun_direction = C3(static_cast<float>(std::cos(elevation) * std::cos(azimuth)), static_cast<float>(std::sin(elevation)),
                         static_cast<float>(std::cos(elevation) * std::sin(azimuth)));
  rig.sun_rgb = draw_light(o.sun_intensity);
  rig.sky_rgb = C3(0.75f, 0.85f, 1.0f) * static_cast<float>(o.sky_intensity * world_rng_.uniform(o.brightness_min, o.brightness_max));
  rig.ambient_rgb = C3::Constant(static_cast<float>(o.ambient));
  rig.exposure = static_cast<float>(std::exp(world_rng_.uniform(std::log(o.exposure_min), std::log(o.exposure_max))));
  ShadowCasters casters;
  for (const SceneObject& object : scene_.objects) {
    if (object.category <= Category::kWindow || object.category == Category::kRug) continue;
    casters.add_object(object.parts);
  }
  bake_lighting(rig, casters, scene_.mesh);
}

Scene Generator::run() {
  scene_.spec = spec_;
  if (world2_) {
    const ClutterOptions& clutter = spec_.world.clutter;
    scene_.mesh.bake_cell_m = static_cast<float>(spec_.world.light.bake_cell_m);
    target_scale_ = std::exp(world_rng_.uniform(std::log(clutter.target_scale_min), std::log(clutter.target_scale_max)));
  }
  build_structure();
  place_living_group();
  for (int i = 0; i < base_.bookshelves; ++i) place_against_wall(Category::kBookshelf);
  for (int i = 0; i < base_.cabinets; ++i) place_against_wall(Category::kCabinet);
  if (base_.dining) place_dining_group();
  for (int i = 0; i < base_.floor_lamps; ++i) place_free(Category::kFloorLamp, 20);
  // The target first, so that it always finds a place; then distractors, among them other
  // target categories.
  if (!place_small(spec_.target, true)) {
    throw std::runtime_error("scene generation could not place the target");  // AOS_DEMAND-like
  }
  if (world2_) {
    if (world_rng_.chance(spec_.world.clutter.occluder_probability)) place_occluder();
    place_world2_distractors();
    light_and_bake();
    return std::move(scene_);
  }
  const int count = 10 + rng_.index(12);
  for (int i = 0; i < count; ++i) {
    Category c = kDistractors[rng_.index(12)];
    if (rng_.chance(0.25)) {
      const auto& targets = target_categories();
      c = targets[rng_.index(6)];
      if (c == spec_.target) continue;  // exactly one object of the target category
    }
    place_small(c, false);
  }
  return std::move(scene_);
}

}  // namespace

std::string_view category_name(Category c) {
  static constexpr std::string_view kNames[kCategoryCount] = {
      "Floor", "Wall", "Ceiling", "Door", "Window", "Sofa", "ArmChair", "CoffeeTable", "SideTable",
      "TVStand", "Television", "Bookshelf", "DiningTable", "Chair", "Cabinet", "FloorLamp", "Rug",
      "Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue", "Book", "Vase", "Bowl",
      "Laptop", "RemoteControl", "Pillow", "TableLamp", "Candle", "Mug", "PictureFrame", "Clock", "Plate", "Figurine", "Jug", "Kettle", "Bin", "Magazine", "Crate", "FlowerPot"};
  return kNames[static_cast<int>(c)];
}

const std::vector<Category>& target_categories() {
  static const std::vector<Category> kTargets = {Category::kBox, Category::kNewspaper, Category::kGarbageCan,
                                                 Category::kWateringCan, Category::kHousePlant, Category::kStatue};
  return kTargets;
}

bool is_target(Category c) { return c >= Category::kBox && c <= Category::kStatue; }

std::optional<Category> target_category(std::string_view name) {
  for (const Category c : target_categories()) {
    if (category_name(c) == name) return c;
  }
  return std::nullopt;
}

const SceneObject& Scene::object(std::uint16_t instance_id) const {
  for (const SceneObject& o : objects) {
    if (o.instance_id == instance_id) return o;
  }
  throw std::out_of_range("no object with instance id " + std::to_string(instance_id));
}

Scene generate_scene(const SceneSpec& spec) {
  if (spec.room < 1 || spec.room > kRoomCount) {
    throw InputError("room must be in 1.." + std::to_string(kRoomCount) + ", got " + std::to_string(spec.room));
  }
  if (!is_target(spec.target)) {
    throw InputError("target must be one of Box, Newspaper, GarbageCan, WateringCan, HousePlant, Statue, got " +
                     std::string(category_name(spec.target)));
  }
  return Generator(spec).run();
}

}  // namespace aos::sim
