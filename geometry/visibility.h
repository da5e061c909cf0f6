#pragma once
// Ray casting over a scene's triangles and exact ground-truth visibility
// (docs/geometry.md, "Visibility"). An AABB tree (CGAL) answers first-hit queries in double
// precision; this is what the benchmark uses for difficulty labels and the oracle, not
// what renders images.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/camera.h"
#include "geometry/scene_mesh.h"

namespace aos::geometry {

struct RayHit {
  double distance = 0.0;  ///< From the ray origin to the hit point, metres.
  int triangle = -1;  ///< Index in the mesh the caster was built from.
  int object_id = -1;
};

struct RayCasterOptions {
  /// Leave this object's triangles out of the tree (-1: keep all). A caster of the
  /// occluders of one target answers its visibility by segment queries, which stop at
  /// the first triangle found instead of searching for the nearest.
  int exclude_object = -1;
};

/// First-hit ray and segment queries over a fixed triangle soup. Thread-safe for queries.
class RayCaster {
 public:
  /// Copies the triangles; the mesh may be discarded afterwards.
  explicit RayCaster(const SceneMesh& mesh, RayCasterOptions options = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  /// The nearest triangle hit by the ray origin + t * direction, t > 0 (any non-zero
  /// direction length), ignoring triangles of `skip_object` (-1 skips none); nullopt if
  /// nothing is hit.
  std::optional<RayHit> first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  int skip_object = -1) const;

  /// True if a triangle of the tree meets the closed segment from a to b.
  bool segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

  /// Triangles in the tree (the excluded object's are not counted).
  int triangle_count() const;
  int excluded_object() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Points on an object's surface with their outward normals.
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

/// `count` points spread over the triangles of `object_id`, area-weighted, from a seeded
/// generator (same seed, same points on every platform).
/// @throws InputError if the object has no triangle of positive area or count < 1.
SurfaceSamples sample_surface(const SceneMesh& mesh, int object_id, int count,
                              std::uint64_t seed = 1);

/// Fraction in [0, 1] of the samples facing the camera (normal towards the camera centre)
/// that are inside the view frustum and not hidden by another object: no triangle of
/// another object crosses the segment from the camera to the sample. The target hiding
/// part of itself does not count as occlusion. 0 if no sample faces the camera.
/// A caster built with exclude_object = object_id answers by segment queries (about 4x
/// faster); any other caster by first hits skipping the object.
double visible_fraction(const RayCaster& caster, const SurfaceSamples& samples, int object_id,
                        const Eigen::Isometry3d& X_WC, const PinholeCamera& camera);

}  // namespace aos::geometry
