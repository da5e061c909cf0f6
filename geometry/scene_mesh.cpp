#include "geometry/scene_mesh.h"

#include <Eigen/Geometry>

namespace aos::geometry {

Eigen::Vector3d SceneMesh::normal(int t) const {
  const Eigen::Vector3i& tri = triangles[t];
  const Eigen::Vector3d n =
      (vertices[tri[1]] - vertices[tri[0]]).cross(vertices[tri[2]] - vertices[tri[0]]);
  const double length = n.norm();
  return length > 0.0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

double SceneMesh::area(int t) const {
  const Eigen::Vector3i& tri = triangles[t];
  return 0.5 *
         (vertices[tri[1]] - vertices[tri[0]]).cross(vertices[tri[2]] - vertices[tri[0]]).norm();
}

void append_box(SceneMesh& mesh, const OrientedBox& box, int object_id) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3d& c : box.corners()) mesh.vertices.push_back(c);
  // Faces of the unit box in corners() order, each as two counter-clockwise triangles
  // seen from outside: -z (0,3,2,1), +z (4,5,6,7), -y (0,1,5,4), +y (3,7,6,2),
  // -x (0,4,7,3), +x (1,2,6,5).
  static constexpr int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                       {3, 7, 6, 2}, {0, 4, 7, 3}, {1, 2, 6, 5}};
  for (const auto& q : kQuads) {
    mesh.triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
    mesh.triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
    mesh.triangle_object.push_back(object_id);
    mesh.triangle_object.push_back(object_id);
  }
}

}  // namespace aos::geometry
