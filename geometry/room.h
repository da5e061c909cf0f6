#pragma once
// Room geometry and the agent's free space (docs/geometry.md, "Free space").
//
// The floor is a simple polygon in the (x, z) plane of the world frame (y up), convex or
// not (an L-shaped room is fine). Obstacles are vertical prisms: a convex footprint in
// (x, z) and a vertical extent [min_y, max_y]. The agent is a vertical cylinder of radius
// AgentBody::radius_m; an obstacle blocks it unless it lies entirely below the step
// height (a rug) or entirely above the body height (a wall shelf).
//
// Queries are exact: each is first decided in double with a rigorous margin and, when the
// margin cannot decide (the disc within 1e-9 m of touching), by CGAL's exact kernel.
// Touching counts as free: a disc whose distance to an obstacle equals the radius is free.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/oriented_box.h"

namespace aos::geometry {

/// A vertical prism that may block the agent.
struct Obstacle {
  std::vector<Eigen::Vector2d> footprint;  ///< Convex polygon, (x, z), counter-clockwise.
  double min_y = 0.0;                      ///< Bottom, metres.
  double max_y = 0.0;                      ///< Top, metres.
  int object_id = -1;                      ///< Caller's id (e.g. instance id), not used here.
};

/// The axis-aligned bounds (min, max) of a polygon's vertices.
Eigen::AlignedBox2d polygon_bounds(const std::vector<Eigen::Vector2d>& polygon);

/// The convex hull of a box's corners projected on (x, z), with its vertical extent.
Obstacle obstacle_from_box(const OrientedBox& box, int object_id = -1);

/// The convex hull of mesh vertices projected on (x, z) (conservative for concave parts).
/// @throws InputError if fewer than 3 vertices or the footprint has zero area.
Obstacle obstacle_from_points(const std::vector<Eigen::Vector3d>& vertices, int object_id = -1);

struct AgentBody {
  double radius_m = 0.2;        ///< AI2-THOR's agent radius.
  double height_m = 1.8;        ///< Obstacles entirely above this do not block.
  double step_height_m = 0.05;  ///< Obstacles entirely below this (rugs) do not block.

  /// True if every field is finite and radius > 0, step_height >= 0, height > step_height.
  bool is_valid(std::string* why) const;
};

struct RoomGeometry {
  std::vector<Eigen::Vector2d> floor;  ///< Simple polygon (x, z), either orientation.
  double wall_height_m = 2.6;          ///< Walls rise from y = 0 to this height.
  std::vector<Obstacle> obstacles;
};

/// Exact free-space queries for one room and one agent body. Thread-safe for queries.
class FreeSpace {
 public:
  /// @throws InputError if the floor is not a simple polygon of >= 3 finite vertices with
  ///         |coordinates| < 1e4 m, an obstacle footprint is not convex and finite, or the
  ///         body is invalid; the message names the field.
  FreeSpace(RoomGeometry room, AgentBody body = {});
  ~FreeSpace();
  FreeSpace(FreeSpace&&) noexcept;
  FreeSpace& operator=(FreeSpace&&) noexcept;

  /// True if the agent's disc centred at p = (x, z) lies inside the floor and clear of
  /// every blocking obstacle footprint.
  bool is_free(const Eigen::Vector2d& p) const;

  /// True if the disc swept from `from` to `to` (a capsule) stays free: both ends free and
  /// the segment at least one radius from every blocking edge, so a move never tunnels
  /// through a thin table leg.
  bool is_move_free(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;

  /// Distance in metres from p to the nearest blocking boundary (floor edge or obstacle
  /// footprint), negative inside an obstacle or outside the floor; double precision, for
  /// diagnostics and smooth solvers, not for decisions.
  double clearance(const Eigen::Vector2d& p) const;

  const RoomGeometry& room() const;
  const AgentBody& body() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aos::geometry
