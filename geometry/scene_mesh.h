#pragma once
// A triangle soup with one object id per triangle: what the ray caster, the visibility
// query and (in src/sim) the renderer consume. Triangles are wound counter-clockwise seen
// from outside, so the right-hand normal (b - a) x (c - a) points out of the object.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/oriented_box.h"

namespace aos::geometry {

struct SceneMesh {
  std::vector<Eigen::Vector3d> vertices;     ///< World frame, metres.
  std::vector<Eigen::Vector3i> triangles;    ///< Indices into vertices, outward winding.
  std::vector<int> triangle_object;          ///< Object id of each triangle.

  int triangle_count() const { return static_cast<int>(triangles.size()); }
  /// Outward unit normal of triangle t (zero for a degenerate triangle).
  Eigen::Vector3d normal(int t) const;
  /// Area of triangle t in square metres.
  double area(int t) const;
};

/// Appends the 12 outward-wound triangles of a box, tagged `object_id`.
void append_box(SceneMesh& mesh, const OrientedBox& box, int object_id);

}  // namespace aos::geometry
