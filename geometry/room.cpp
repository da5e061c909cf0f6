// Free-space queries. The only CGAL translation unit for 2D geometry: exact predicates
// (Epick) for point-in-polygon and convexity, exact constructions (Epeck) for squared
// distances that the double filter cannot decide.
#include "geometry/room.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/squared_distance_2.h>

#include <algorithm>
#include <cmath>

#include "src/common/error.h"

namespace aos::geometry {

namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using Epeck = CGAL::Exact_predicates_exact_constructions_kernel;

constexpr double kMaxCoordinate = 1e4;
// Squared-distance margin of the double filter (m^2). For |coordinates| < 1e4 m the
// double error of a squared distance near r^2 is below 1e-12 m^2.
constexpr double kFilterMargin = 1e-9;

Epick::Point_2 to_epick(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }
Epeck::Point_2 to_epeck(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

double dist2_point_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (p - (a + t * ab)).squaredNorm();
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double dist2_segment_segment(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                             const Eigen::Vector2d& q0, const Eigen::Vector2d& q1) {
  const double d1 = cross(p1 - p0, q0 - p0), d2 = cross(p1 - p0, q1 - p0);
  const double d3 = cross(q1 - q0, p0 - q0), d4 = cross(q1 - q0, p1 - q0);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return 0.0;  // proper crossing
  }
  return std::min({dist2_point_segment(p0, q0, q1), dist2_point_segment(p1, q0, q1),
                   dist2_point_segment(q0, p0, p1), dist2_point_segment(q1, p0, p1)});
}

struct Box2 {
  double min_x, min_z, max_x, max_z;
  bool overlaps(const Box2& o) const {
    return min_x <= o.max_x && o.min_x <= max_x && min_z <= o.max_z && o.min_z <= max_z;
  }
};

Box2 bounds(const std::vector<Eigen::Vector2d>& points, double grow) {
  Box2 b{HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const auto& p : points) {
    b.min_x = std::min(b.min_x, p.x()), b.max_x = std::max(b.max_x, p.x());
    b.min_z = std::min(b.min_z, p.y()), b.max_z = std::max(b.max_z, p.y());
  }
  b.min_x -= grow, b.min_z -= grow, b.max_x += grow, b.max_z += grow;
  return b;
}

void check_point(const Eigen::Vector2d& p, const std::string& field) {
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(p[i]) || std::abs(p[i]) >= kMaxCoordinate) {
      throw InputError(field + (i == 0 ? ".x" : ".z") + " must be finite with |value| < 1e4 m, got " +
                       format_short(p[i]));
    }
  }
}

std::vector<Eigen::Vector2d> convex_hull(const std::vector<Eigen::Vector2d>& points) {
  std::vector<Epick::Point_2> in, out;
  in.reserve(points.size());
  for (const auto& p : points) in.push_back(to_epick(p));
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));  // counter-clockwise
  std::vector<Eigen::Vector2d> hull;
  for (const auto& p : out) hull.emplace_back(p.x(), p.y());
  return hull;
}

}  // namespace

Eigen::AlignedBox2d polygon_bounds(const std::vector<Eigen::Vector2d>& polygon) {
  Eigen::AlignedBox2d box;  // empty
  for (const auto& p : polygon) box.extend(p);
  return box;
}

Obstacle obstacle_from_box(const OrientedBox& box, int object_id) {
  std::vector<Eigen::Vector3d> corners;
  for (const auto& c : box.corners()) corners.push_back(c);
  return obstacle_from_points(corners, object_id);
}

Obstacle obstacle_from_points(const std::vector<Eigen::Vector3d>& vertices, int object_id) {
  if (vertices.size() < 3) {
    throw InputError("obstacle " + std::to_string(object_id) + ": needs >= 3 vertices, got " +
                     std::to_string(vertices.size()));
  }
  Obstacle obstacle;
  obstacle.object_id = object_id;
  obstacle.min_y = HUGE_VAL;
  obstacle.max_y = -HUGE_VAL;
  std::vector<Eigen::Vector2d> xz;
  for (const auto& v : vertices) {
    xz.emplace_back(v.x(), v.z());
    obstacle.min_y = std::min(obstacle.min_y, v.y());
    obstacle.max_y = std::max(obstacle.max_y, v.y());
  }
  obstacle.footprint = convex_hull(xz);
  if (obstacle.footprint.size() < 3) {
    throw InputError("obstacle " + std::to_string(object_id) + ": footprint has zero area");
  }
  return obstacle;
}

bool AgentBody::is_valid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (!std::isfinite(radius_m) || !(radius_m > 0.0)) {
    return fail("radius_m must be finite and > 0, got " + format_short(radius_m));
  }
  if (!std::isfinite(step_height_m) || step_height_m < 0.0) {
    return fail("step_height_m must be finite and >= 0, got " + format_short(step_height_m));
  }
  if (!std::isfinite(height_m) || !(height_m > step_height_m)) {
    return fail("height_m must be finite and > step_height_m, got " + format_short(height_m));
  }
  return true;
}

struct FreeSpace::Impl {
  RoomGeometry room;
  AgentBody body;
  double r2 = 0.0;
  Epeck::FT r2_exact;
  std::vector<Epick::Point_2> floor_points;
  struct Blocker {
    const Obstacle* obstacle;
    Box2 box;  // footprint bounds grown by the radius
    std::vector<Epick::Point_2> points;
  };
  std::vector<Blocker> blockers;

  // True if squared distance d2 (double) between the two features is >= r^2, exactly.
  template <typename ExactDistance>
  bool at_least_radius(double d2, ExactDistance&& exact) const {
    if (d2 > r2 + kFilterMargin) return true;
    if (d2 < r2 - kFilterMargin) return false;
    return CGAL::compare(exact(), r2_exact) != CGAL::SMALLER;
  }

  bool point_clear_of_edges(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) const {
    for (size_t i = 0, n = poly.size(); i < n; ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % n];
      const bool clear = at_least_radius(dist2_point_segment(p, a, b), [&] {
        return CGAL::squared_distance(to_epeck(p), Epeck::Segment_2(to_epeck(a), to_epeck(b)));
      });
      if (!clear) return false;
    }
    return true;
  }

  bool segment_clear_of_edges(const Eigen::Vector2d& p, const Eigen::Vector2d& q,
                              const std::vector<Eigen::Vector2d>& poly) const {
    for (size_t i = 0, n = poly.size(); i < n; ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % n];
      const bool clear = at_least_radius(dist2_segment_segment(p, q, a, b), [&] {
        return CGAL::squared_distance(Epeck::Segment_2(to_epeck(p), to_epeck(q)),
                                      Epeck::Segment_2(to_epeck(a), to_epeck(b)));
      });
      if (!clear) return false;
    }
    return true;
  }

  bool disc_free(const Eigen::Vector2d& p) const {
    if (CGAL::bounded_side_2(floor_points.begin(), floor_points.end(), to_epick(p), Epick()) !=
        CGAL::ON_BOUNDED_SIDE) {
      return false;
    }
    if (!point_clear_of_edges(p, room.floor)) return false;
    const Box2 here{p.x(), p.y(), p.x(), p.y()};
    for (const Blocker& blocker : blockers) {
      if (!blocker.box.overlaps(here)) continue;
      if (CGAL::bounded_side_2(blocker.points.begin(), blocker.points.end(), to_epick(p),
                               Epick()) != CGAL::ON_UNBOUNDED_SIDE) {
        return false;
      }
      if (!point_clear_of_edges(p, blocker.obstacle->footprint)) return false;
    }
    return true;
  }
};

FreeSpace::FreeSpace(RoomGeometry room, AgentBody body) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!body.is_valid(&why)) throw InputError("agent body: " + why);
  if (room.floor.size() < 3) {
    throw InputError("room floor: needs >= 3 vertices, got " + std::to_string(room.floor.size()));
  }
  for (size_t i = 0; i < room.floor.size(); ++i) {
    check_point(room.floor[i], "room floor vertex " + std::to_string(i));
  }
  CGAL::Polygon_2<Epick> floor;
  for (const auto& p : room.floor) floor.push_back(to_epick(p));
  if (!floor.is_simple()) throw InputError("room floor: polygon is not simple (edges cross)");
  if (floor.orientation() == CGAL::CLOCKWISE) std::reverse(room.floor.begin(), room.floor.end());
  if (!std::isfinite(room.wall_height_m) || !(room.wall_height_m > 0.0)) {
    throw InputError("room wall_height_m must be finite and > 0, got " +
                     format_short(room.wall_height_m));
  }
  for (size_t i = 0; i < room.obstacles.size(); ++i) {
    const Obstacle& o = room.obstacles[i];
    const std::string name = "obstacle " + std::to_string(i);
    if (o.footprint.size() < 3) throw InputError(name + ": footprint needs >= 3 vertices");
    for (size_t k = 0; k < o.footprint.size(); ++k) {
      check_point(o.footprint[k], name + " footprint vertex " + std::to_string(k));
    }
    CGAL::Polygon_2<Epick> poly;
    for (const auto& p : o.footprint) poly.push_back(to_epick(p));
    if (!poly.is_simple() || !poly.is_convex() || poly.orientation() != CGAL::COUNTERCLOCKWISE) {
      throw InputError(name + ": footprint must be a counter-clockwise convex polygon");
    }
    if (!std::isfinite(o.min_y) || !std::isfinite(o.max_y) || o.min_y > o.max_y) {
      throw InputError(name + ": needs finite min_y <= max_y, got " + format_short(o.min_y) +
                       ", " + format_short(o.max_y));
    }
  }
  impl_->room = std::move(room);
  impl_->body = body;
  impl_->r2 = body.radius_m * body.radius_m;
  impl_->r2_exact = Epeck::FT(body.radius_m) * Epeck::FT(body.radius_m);
  for (const auto& p : impl_->room.floor) impl_->floor_points.push_back(to_epick(p));
  for (const Obstacle& o : impl_->room.obstacles) {
    const bool blocks = o.max_y > body.step_height_m && o.min_y < body.height_m;
    if (!blocks) continue;
    Impl::Blocker blocker{&o, bounds(o.footprint, body.radius_m), {}};
    for (const auto& p : o.footprint) blocker.points.push_back(to_epick(p));
    impl_->blockers.push_back(std::move(blocker));
  }
}

FreeSpace::~FreeSpace() = default;
FreeSpace::FreeSpace(FreeSpace&&) noexcept = default;
FreeSpace& FreeSpace::operator=(FreeSpace&&) noexcept = default;

bool FreeSpace::is_free(const Eigen::Vector2d& p) const {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return false;
  return impl_->disc_free(p);
}

bool FreeSpace::is_move_free(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const {
  if (!is_free(from) || !is_free(to)) return false;
  const Impl& m = *impl_;
  if (!m.segment_clear_of_edges(from, to, m.room.floor)) return false;
  const Box2 swept{std::min(from.x(), to.x()), std::min(from.y(), to.y()), std::max(from.x(), to.x()),
                   std::max(from.y(), to.y())};  // no allocation: this runs every step
  for (const Impl::Blocker& blocker : m.blockers) {
    if (!blocker.box.overlaps(swept)) continue;
    if (!m.segment_clear_of_edges(from, to, blocker.obstacle->footprint)) return false;
  }
  return true;
}

double FreeSpace::clearance(const Eigen::Vector2d& p) const {
  const Impl& m = *impl_;
  auto distance_to_edges = [&p](const std::vector<Eigen::Vector2d>& poly) {
    double best = HUGE_VAL;
    for (size_t i = 0, n = poly.size(); i < n; ++i) {
      best = std::min(best, dist2_point_segment(p, poly[i], poly[(i + 1) % n]));
    }
    return std::sqrt(best);
  };
  const bool in_floor = CGAL::bounded_side_2(m.floor_points.begin(), m.floor_points.end(),
                                             to_epick(p), Epick()) == CGAL::ON_BOUNDED_SIDE;
  double result = in_floor ? distance_to_edges(m.room.floor) : -distance_to_edges(m.room.floor);
  for (const Impl::Blocker& blocker : m.blockers) {
    const bool inside = CGAL::bounded_side_2(blocker.points.begin(), blocker.points.end(),
                                             to_epick(p), Epick()) == CGAL::ON_BOUNDED_SIDE;
    const double d = distance_to_edges(blocker.obstacle->footprint);
    result = std::min(result, inside ? -d : d);
  }
  return result;
}

const RoomGeometry& FreeSpace::room() const { return impl_->room; }
const AgentBody& FreeSpace::body() const { return impl_->body; }

}  // namespace aos::geometry
