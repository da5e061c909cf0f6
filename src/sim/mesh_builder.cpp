#include "src/sim/mesh_builder.h"

#include <algorithm>
#include <cmath>

#include "geometry/scene_mesh.h"
#include "src/common/error.h"

namespace aos::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::uint8_t to_byte(float x) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(x * 255.0f), 0L, 255L));
}
}  // namespace

float shade(const Eigen::Vector3f& n) {
  static const Eigen::Vector3f kKey = Eigen::Vector3f(0.45f, 0.8f, 0.35f).normalized();
  static const Eigen::Vector3f kFill = Eigen::Vector3f(-0.5f, 0.25f, -0.6f).normalized();
  // A sky term keeps down-facing surfaces (the ceiling) from going black.
  return 0.42f + 0.48f * std::max(0.0f, n.dot(kKey)) + 0.2f * std::max(0.0f, n.dot(kFill)) +
         0.12f * std::max(0.0f, -n.y());
}

MeshBuilder::MeshBuilder(RenderMesh& mesh, std::uint16_t instance,
                         const Eigen::Vector3d& position_W, double yaw_rad)
    : MeshBuilder(&mesh, instance, position_W, yaw_rad) {}

MeshBuilder MeshBuilder::bounds_only(const Eigen::Vector3d& position_W, double yaw_rad) {
  return MeshBuilder(nullptr, 0, position_W, yaw_rad);
}

MeshBuilder::MeshBuilder(RenderMesh* mesh, std::uint16_t instance, const Eigen::Vector3d& position_W, double yaw_rad)
    : mesh_(mesh), instance_(instance), position_W_(position_W), yaw_(yaw_rad),
      R_WO_(geometry::yaw_rotation(yaw_rad)) {
  object_.first_triangle = mesh ? static_cast<int>(mesh->triangles.size()) : 0;
  object_.first_vertex = mesh ? static_cast<int>(mesh->positions.size()) : 0;
  object_.instance = instance;
  object_.bounds.setEmpty();
  local_bounds_.setEmpty();
}

int MeshBuilder::add_vertex(const Eigen::Vector3d& p_O, const Eigen::Vector2f& uv) {
  local_bounds_.extend(p_O);
  if (mesh_ == nullptr) return 0;
  const Eigen::Vector3d p_W = R_WO_ * p_O + position_W_;
  mesh_->positions.push_back(p_W.cast<float>());
  mesh_->pattern_uv.push_back(uv);
  object_.bounds.extend(p_W.cast<float>());
  return static_cast<int>(mesh_->positions.size()) - 1;
}

void MeshBuilder::add_triangle(int a, int b, int c, const Surface& s) {
  if (mesh_ == nullptr) return;
  const Eigen::Vector3f& pa = mesh_->positions[a];
  const Eigen::Vector3f n = (mesh_->positions[b] - pa).cross(mesh_->positions[c] - pa);
  const float length = n.norm();
  if (!(length > 1e-12f)) return;  // degenerate: nothing to draw
  // World 2 bakes light per vertex later (lighting.h): the triangle keeps its albedos.
  const float light = mesh_->bake_cell_m > 0.0f ? 1.0f : shade(n / length);
  RenderTriangle t;
  t.v = {a, b, c};
  t.instance = instance_;
  t.pattern = s.pattern;
  for (int i = 0; i < 3; ++i) {
    t.rgb_a[i] = to_byte(s.color_a[i] * light);
    t.rgb_b[i] = to_byte(s.color_b[i] * light);
  }
  mesh_->triangles.push_back(t);
}

void MeshBuilder::add_quad(const std::array<Eigen::Vector3d, 4>& p, const Surface& s) {
  const Eigen::Vector3d e0 = p[1] - p[0], e1 = p[3] - p[0];
  const double l0 = std::max(e0.norm(), 1e-9), l1 = std::max(e1.norm(), 1e-9);
  const double cell = mesh_ != nullptr ? mesh_->bake_cell_m : 0.0;
  if (cell > 0.0 && std::max(l0, l1) > cell) {
    add_grid(p, s, static_cast<int>(std::ceil(l0 / cell)), static_cast<int>(std::ceil(l1 / cell)));
    return;
  }
  int idx[4];
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d d = p[k] - p[0];
    // Pattern coordinates anchored to the object: offset by the quad origin in O.
    const float u = static_cast<float>((d.dot(e0) / l0 + p[0].dot(e0) / l0) / s.period_m);
    const float v = static_cast<float>((d.dot(e1) / l1 + p[0].dot(e1) / l1) / s.period_m);
    idx[k] = add_vertex(p[k], {u, v});
  }
  add_triangle(idx[0], idx[1], idx[2], s);
  add_triangle(idx[0], idx[2], idx[3], s);
}

void MeshBuilder::add_grid(const std::array<Eigen::Vector3d, 4>& p, const Surface& s, int n0, int n1) {
  const Eigen::Vector3d e0 = p[1] - p[0], e1 = p[3] - p[0];
  const double l0 = std::max(e0.norm(), 1e-9), l1 = std::max(e1.norm(), 1e-9);
  const int first = static_cast<int>(mesh_->positions.size());
  for (int j = 0; j <= n1; ++j) {
    for (int i = 0; i <= n0; ++i) {
      const double a = static_cast<double>(i) / n0, b = static_cast<double>(j) / n1;
      // Bilinear in the corners, so that the grid's border lies on the quad's edges.
      const Eigen::Vector3d q = (1 - b) * ((1 - a) * p[0] + a * p[1]) + b * ((1 - a) * p[3] + a * p[2]);
      const Eigen::Vector3d d = q - p[0];
      const float u = static_cast<float>((d.dot(e0) / l0 + p[0].dot(e0) / l0) / s.period_m);
      const float v = static_cast<float>((d.dot(e1) / l1 + p[0].dot(e1) / l1) / s.period_m);
      add_vertex(q, {u, v});
    }
  }
  auto at = [&](int i, int j) { return first + j * (n0 + 1) + i; };
  for (int j = 0; j < n1; ++j) {
    for (int i = 0; i < n0; ++i) {
      add_triangle(at(i, j), at(i + 1, j), at(i + 1, j + 1), s);
      add_triangle(at(i, j), at(i + 1, j + 1), at(i, j + 1), s);
    }
  }
}

void MeshBuilder::rotated_box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size,
                              const Eigen::Matrix3d& R_OB, const Surface& s) {
  const auto c = geometry::OrientedBox{center_O, size, R_OB}.corners();
  for (const auto& q : geometry::kBoxFaceQuads) add_quad({c[q[0]], c[q[1]], c[q[2]], c[q[3]]}, s);
  parts_.push_back(geometry::OrientedBox{R_WO_ * center_O + position_W_, size, R_WO_ * R_OB});
}

void MeshBuilder::box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size,
                      const Surface& s, double yaw_rad) {
  rotated_box(center_O, size, geometry::yaw_rotation(yaw_rad), s);
}

void MeshBuilder::tilted_box(const Eigen::Vector3d& center_O, const Eigen::Vector3d& size,
                             double pitch_rad, const Surface& s) {
  rotated_box(center_O, size, Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()).toRotationMatrix(), s);
}

void MeshBuilder::frustum(const Eigen::Vector3d& bottom, double r0, double r1, double height,
                          int segments, const Surface& s, bool caps) {
  AOS_DEMAND(segments >= 3 && height > 0 && r0 >= 0 && r1 >= 0);
  const double slant = std::hypot(r1 - r0, height);
  auto ring = [&](double r, double y, double a) {
    return Eigen::Vector3d(bottom.x() + r * std::sin(a), bottom.y() + y, bottom.z() + r * std::cos(a));
  };
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * kPi * i / segments, a1 = 2 * kPi * (i + 1) / segments;
    const Eigen::Vector3d p00 = ring(r0, 0, a0), p01 = ring(r0, 0, a1);
    const Eigen::Vector3d p10 = ring(r1, height, a0), p11 = ring(r1, height, a1);
    const float u0 = static_cast<float>(a0 * std::max(r0, r1) / s.period_m);
    const float u1 = static_cast<float>(a1 * std::max(r0, r1) / s.period_m);
    const float v1 = static_cast<float>(slant / s.period_m);
    const int i00 = add_vertex(p00, {u0, 0}), i01 = add_vertex(p01, {u1, 0});
    const int i10 = add_vertex(p10, {u0, v1}), i11 = add_vertex(p11, {u1, v1});
    // Outward: counter-clockwise seen from outside (angles grow from +z towards +x).
    add_triangle(i00, i01, i11, s);
    add_triangle(i00, i11, i10, s);
    if (caps) {
      const Eigen::Vector3d top_c = bottom + Eigen::Vector3d(0, height, 0);
      auto cap_uv = [&](const Eigen::Vector3d& p) {
        return Eigen::Vector2f(static_cast<float>(p.x() / s.period_m), static_cast<float>(p.z() / s.period_m));
      };
      if (r1 > 0) {
        const int c = add_vertex(top_c, cap_uv(top_c));
        const int a = add_vertex(p10, cap_uv(p10)), b = add_vertex(p11, cap_uv(p11));
        add_triangle(c, a, b, s);
      }
      if (r0 > 0) {
        const int c = add_vertex(bottom, cap_uv(bottom));
        const int a = add_vertex(p00, cap_uv(p00)), b = add_vertex(p01, cap_uv(p01));
        add_triangle(c, b, a, s);
      }
    }
  }
  const double r = std::max(r0, r1);
  parts_.push_back(geometry::OrientedBox{R_WO_ * (bottom + Eigen::Vector3d(0, height / 2, 0)) + position_W_,
                                         {2 * r, height, 2 * r}, R_WO_});
}

void MeshBuilder::ellipsoid(const Eigen::Vector3d& center, const Eigen::Vector3d& radii, int rings,
                            int segments, const Surface& s) {
  AOS_DEMAND(rings >= 2 && segments >= 3);
  auto point = [&](int ring, int seg) {
    const double theta = kPi * ring / rings;  // 0 at the top
    const double phi = 2 * kPi * seg / segments;
    return Eigen::Vector3d(center.x() + radii.x() * std::sin(theta) * std::sin(phi),
                           center.y() + radii.y() * std::cos(theta),
                           center.z() + radii.z() * std::sin(theta) * std::cos(phi));
  };
  const double r = radii.maxCoeff();
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3d p00 = point(i, j), p01 = point(i, j + 1);
      const Eigen::Vector3d p10 = point(i + 1, j), p11 = point(i + 1, j + 1);
      auto uv = [&](int ring, int seg) {
        return Eigen::Vector2f(static_cast<float>(2 * kPi * seg / segments * r / s.period_m),
                               static_cast<float>(kPi * ring / rings * r / s.period_m));
      };
      const int a = add_vertex(p00, uv(i, j)), b = add_vertex(p01, uv(i, j + 1));
      const int c = add_vertex(p11, uv(i + 1, j + 1)), d = add_vertex(p10, uv(i + 1, j));
      // Seen from outside, (ring i, seg j) -> (i+1, j) -> (i+1, j+1) is counter-clockwise.
      add_triangle(a, d, c, s);
      add_triangle(a, c, b, s);
    }
  }
  parts_.push_back(geometry::OrientedBox{R_WO_ * center + position_W_, 2 * radii, R_WO_});
}

geometry::OrientedBox MeshBuilder::finish() {
  if (mesh_ != nullptr) {
    object_.triangle_count = static_cast<int>(mesh_->triangles.size()) - object_.first_triangle;
    object_.vertex_count = static_cast<int>(mesh_->positions.size()) - object_.first_vertex;
    mesh_->objects.push_back(object_);
  }
  const Eigen::Vector3d center_O = local_bounds_.center();
  return geometry::OrientedBox{R_WO_ * center_O + position_W_, local_bounds_.sizes(), R_WO_};
}

}  // namespace aos::sim
