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
  for (const auto& q : kBoxFaceQuads) {  // two triangles a face
    mesh.triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
    mesh.triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
    mesh.triangle_object.push_back(object_id);
    mesh.triangle_object.push_back(object_id);
  }
}

}  // namespace aos::geometry
