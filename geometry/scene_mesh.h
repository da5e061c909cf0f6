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

/// The six faces of a box as corner indices of OrientedBox::corners(), each counter-
/// clockwise seen from outside: -z, +z, -y, +y, -x, +x.
inline constexpr int kBoxFaceQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                            {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};

/// Appends the 12 outward-wound triangles of a box, tagged `object_id`.
void append_box(SceneMesh& mesh, const OrientedBox& box, int object_id);

}  // namespace aos::geometry
