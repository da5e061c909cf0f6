// The only CGAL translation unit for 3D queries: an AABB tree of Simple_cartesian<double>
// triangles for first-hit rays.
#include "geometry/visibility.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>

#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::geometry {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<Kernel::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Kernel::Point_3 to_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

struct RayCaster::Impl {
  Triangles triangles;
  std::vector<int> object_of;
  std::vector<int> mesh_index;  // of each tree triangle in the mesh
  Tree tree;
  int excluded_object = -1;
};

RayCaster::RayCaster(const SceneMesh& mesh, RayCasterOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->excluded_object = options.exclude_object;
  impl_->triangles.reserve(mesh.triangles.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (mesh.triangle_object[i] == options.exclude_object) continue;
    const Eigen::Vector3i& t = mesh.triangles[i];
    impl_->triangles.emplace_back(to_point(mesh.vertices[t[0]]), to_point(mesh.vertices[t[1]]),
                                  to_point(mesh.vertices[t[2]]));
    impl_->object_of.push_back(mesh.triangle_object[i]);
    impl_->mesh_index.push_back(static_cast<int>(i));
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

int RayCaster::triangle_count() const { return static_cast<int>(impl_->triangles.size()); }
int RayCaster::excluded_object() const { return impl_->excluded_object; }

bool RayCaster::segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  if (impl_->triangles.empty()) return false;
  return impl_->tree.do_intersect(Kernel::Segment_3(to_point(a), to_point(b)));
}

std::optional<RayHit> RayCaster::first_hit(const Eigen::Vector3d& origin,
                                           const Eigen::Vector3d& direction,
                                           int skip_object) const {
  const Impl& m = *impl_;
  if (m.triangles.empty()) return std::nullopt;
  const Kernel::Ray_3 ray(to_point(origin), Kernel::Vector_3(direction.x(), direction.y(),
                                                             direction.z()));
  const auto begin = m.triangles.cbegin();
  const auto skip = [&](Triangles::const_iterator it) {
    return skip_object >= 0 && m.object_of[it - begin] == skip_object;
  };
  const auto hit = m.tree.first_intersection(ray, skip);
  if (!hit) return std::nullopt;
  // The intersection is a point, or a segment for a ray lying in the triangle's plane.
  Eigen::Vector3d p;
  if (const Kernel::Point_3* point = boost::get<Kernel::Point_3>(&hit->first)) {
    p = Eigen::Vector3d(point->x(), point->y(), point->z());
  } else if (const Kernel::Segment_3* segment = boost::get<Kernel::Segment_3>(&hit->first)) {
    const Kernel::Point_3& a = segment->source();
    const Kernel::Point_3& b = segment->target();
    const Eigen::Vector3d pa(a.x(), a.y(), a.z()), pb(b.x(), b.y(), b.z());
    p = (pa - origin).squaredNorm() < (pb - origin).squaredNorm() ? pa : pb;
  } else {
    return std::nullopt;
  }
  RayHit result;
  const auto index = hit->second - begin;
  result.triangle = m.mesh_index[index];
  result.object_id = m.object_of[index];
  result.distance = (p - origin).norm();
  return result;
}

SurfaceSamples sample_surface(const SceneMesh& mesh, int object_id, int count,
                              std::uint64_t seed) {
  if (count < 1) throw InputError("sample count must be >= 1, got " + std::to_string(count));
  std::vector<int> tris;
  std::vector<double> cumulative;
  double total = 0.0;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    if (mesh.triangle_object[t] != object_id) continue;
    const double a = mesh.area(t);
    if (!(a > 0.0)) continue;
    total += a;
    tris.push_back(t);
    cumulative.push_back(total);
  }
  if (tris.empty()) {
    throw InputError("object " + std::to_string(object_id) + " has no triangle of positive area");
  }
  Random rng(seed);
  SurfaceSamples samples;
  samples.points.reserve(count);
  samples.normals.reserve(count);
  for (int i = 0; i < count; ++i) {
    // Stratified over the total area: sample i picks from [(i + r) / count).
    const double target = (i + rng.uniform()) / count * total;
    const size_t k = std::min(tris.size() - 1,
                              static_cast<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(),
                                                                   target) - cumulative.begin()));
    const Eigen::Vector3i& tri = mesh.triangles[tris[k]];
    double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    const Eigen::Vector3d p = (1 - r1) * mesh.vertices[tri[0]] + r1 * (1 - r2) * mesh.vertices[tri[1]] +
                              r1 * r2 * mesh.vertices[tri[2]];
    samples.points.push_back(p);
    samples.normals.push_back(mesh.normal(tris[k]));
  }
  return samples;
}

double visible_fraction(const RayCaster& caster, const SurfaceSamples& samples, int object_id,
                        const Eigen::Isometry3d& X_WC, const PinholeCamera& camera) {
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  const Eigen::Vector3d eye = X_WC.translation();
  const bool occluders_only = object_id >= 0 && caster.excluded_object() == object_id;
  int facing = 0, visible = 0;
  for (size_t i = 0; i < samples.points.size(); ++i) {
    const Eigen::Vector3d& p = samples.points[i];
    const Eigen::Vector3d to_eye = eye - p;
    if (!(samples.normals[i].dot(to_eye) > 0.0)) continue;
    ++facing;
    if (!camera.in_view(X_CW * p)) continue;
    const double distance = to_eye.norm();
    // Occluded if another object is hit before the sample (1e-7 m slack for rounding).
    if (occluders_only) {
      if (caster.segment_blocked(eye, p + (1e-7 / distance) * to_eye)) continue;
    } else {
      const auto hit = caster.first_hit(eye, -to_eye / distance, object_id);
      if (hit && hit->distance < distance - 1e-7) continue;
    }
    ++visible;
  }
  return facing == 0 ? 0.0 : static_cast<double>(visible) / facing;
}

}  // namespace aos::geometry
