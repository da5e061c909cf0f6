#pragma once
// Builds one object's triangles from primitives given in the object's frame O, placed in
// the world by X_WO. Every primitive also records a collision box (its bounding box), used
// for obstacles, interpenetration checks and the object's ground-truth box.

#include <vector>

#include "geometry/oriented_box.h"
#include "src/sim/render_mesh.h"

namespace aos::sim {

class MeshBuilder {
 public:
  /// Starts object `instance`; triangles go to `mesh`. X_WO must be a yaw-only pose.
  MeshBuilder(RenderMesh& mesh, std::uint16_t instance, const Eigen::Vector3d& position_W,
              double yaw_rad);
  /// A builder that keeps no triangles, only the bounds and the parts' boxes: finish()
  /// returns what it would with a mesh (the same vertices extend the same bounds), at a
  /// fraction of the cost. The scene generator sizes every candidate shape this way.
  static MeshBuilder bounds_only(const Eigen::Vector3d& position_W, double yaw_rad);

  /// Axis-aligned box in O (optionally turned by yaw_rad about its own vertical axis).
  void box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size, const Surface& s,
           double yaw_rad = 0.0);
  /// Vertical frustum (cylinder if radii are equal) standing on bottom_center_O.
  void frustum(const Eigen::Vector3d& bottom_center_O, double radius_bottom, double radius_top,
               double height, int segments, const Surface& s, bool caps = true);
  /// Ellipsoid with semi-axes `radii` centred at center_O.
  void ellipsoid(const Eigen::Vector3d& center_O, const Eigen::Vector3d& radii, int rings,
                 int segments, const Surface& s);
  /// A box tilted by pitch_rad about O's x axis (for spouts, leaning parts).
  void tilted_box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size, double pitch_rad,
                  const Surface& s);

  /// Closes the object: records its RenderObject. Returns the world-frame oriented box
  /// bounding all parts (yaw of the object, extents of the parts in O).
  geometry::OrientedBox finish();

  /// World-frame collision boxes of the parts added so far.
  const std::vector<geometry::OrientedBox>& parts() const { return parts_; }

 private:
  int add_vertex(const Eigen::Vector3d& p_O, const Eigen::Vector2f& uv);
  void add_triangle(int a, int b, int c, const Surface& s);
  void add_quad(const std::array<Eigen::Vector3d, 4>& p_O, const Surface& s);  // CCW outside
  // World 2: the quad as an n0 x n1 grid of quads sharing their vertices (RenderMesh::bake_cell_m).
  void add_grid(const std::array<Eigen::Vector3d, 4>& p_O, const Surface& s, int n0, int n1);
  void rotated_box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size, const Eigen::Matrix3d& R_OB,
                   const Surface& s);

  MeshBuilder(RenderMesh* mesh, std::uint16_t instance, const Eigen::Vector3d& position_W, double yaw_rad);

  RenderMesh* mesh_;  // null: bounds only
  std::uint16_t instance_;
  Eigen::Vector3d position_W_;
  double yaw_;
  Eigen::Matrix3d R_WO_;
  RenderObject object_;
  Eigen::AlignedBox3d local_bounds_;
  std::vector<geometry::OrientedBox> parts_;
};

}  // namespace aos::sim
