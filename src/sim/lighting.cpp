#include "src/sim/lighting.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace aos::sim {

void ShadowCasters::add_object(const std::vector<geometry::OrientedBox>& parts) {
  Group g;
  g.first = static_cast<int>(boxes_.size());
  g.bounds.setEmpty();
  for (const geometry::OrientedBox& part : parts) {
    Box b;
    b.R_WB_transposed = part.rotation.transpose().cast<float>();
    b.centre = part.center.cast<float>();
    b.half = (0.5 * part.size).cast<float>();
    for (const Eigen::Vector3d& c : part.corners()) g.bounds.extend(c.cast<float>());
    boxes_.push_back(b);
  }
  g.count = static_cast<int>(boxes_.size()) - g.first;
  if (g.count > 0) groups_.push_back(g);
}

namespace {

// Slab test of the segment p + t d, t in (0, max_t], against an axis-aligned box [lo, hi];
// a segment starting inside never hits.
bool segment_hits(const Eigen::Vector3f& p, const Eigen::Vector3f& d, float max_t, const Eigen::Vector3f& lo,
                  const Eigen::Vector3f& hi) {
  if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) return false;
  float t0 = 0.0f, t1 = max_t;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12f) {
      if (p[a] < lo[a] || p[a] > hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (lo[a] - p[a]) * inv, tb = (hi[a] - p[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

bool ShadowCasters::blocked(const Eigen::Vector3f& p, const Eigen::Vector3f& d, float max_t) const {
  for (const Group& g : groups_) {
    // The group's bounds enclose every box, so a segment starting inside them is tested
    // box by box (it may start inside one part and be blocked by another).
    const bool inside = g.bounds.contains(p);
    if (!inside && !segment_hits(p, d, max_t, g.bounds.min(), g.bounds.max())) continue;
    for (int k = g.first; k < g.first + g.count; ++k) {
      const Box& b = boxes_[k];
      const Eigen::Vector3f q = b.R_WB_transposed * (p - b.centre), e = b.R_WB_transposed * d;
      if (segment_hits(q, e, max_t, -b.half, b.half)) return true;
    }
  }
  return false;
}

void bake_lighting(const LightRig& rig, const ShadowCasters& casters, RenderMesh& mesh) {
  const size_t n = mesh.positions.size();
  // Every vertex belongs to the triangles of one face (the builder gives each face its own
  // vertices), so a vertex's normal is its triangles' normal.
  std::vector<Eigen::Vector3f> normal(n, Eigen::Vector3f::Zero());
  for (const RenderTriangle& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.positions[t.v[0]];
    const Eigen::Vector3f f = (mesh.positions[t.v[1]] - a).cross(mesh.positions[t.v[2]] - a);
    for (const int v : t.v) normal[v] = f;
  }
  const WindowOpening& w = rig.window;
  const float window_area = 4.0f * w.half_width * w.half_height;
  const float sun_through = rig.sun_direction.dot(w.inward);  // < 0: the sun is outside
  mesh.vertex_light.assign(n, Eigen::Vector3f::Zero());
  for (size_t v = 0; v < n; ++v) {
    const float length = normal[v].norm();
    Eigen::Vector3f light = rig.ambient_rgb;
    if (length > 0.0f) {
      const Eigen::Vector3f nrm = normal[v] / length;
      light *= 0.85f + 0.15f * nrm.y();  // a little more bounced light from above
      const Eigen::Vector3f p = mesh.positions[v] + 0.002f * nrm;
      // The ceiling lamp.
      Eigen::Vector3f to = rig.ceiling_position - p;
      float d = to.norm();
      if (d > 1e-4f) {
        to /= d;
        const float cosine = nrm.dot(to);
        if (cosine > 0.0f && !casters.blocked(p, to, d)) {
          const float r = d / rig.ceiling_falloff_m;
          light += rig.ceiling_rgb * (cosine / (1.0f + r * r));
        }
      }
      // The sun, where its ray from the vertex leaves through the window.
      const float sun_cosine = nrm.dot(rig.sun_direction);
      if (sun_cosine > 0.0f && sun_through < -1e-4f) {
        const float t = (w.centre - p).dot(w.inward) / sun_through;
        if (t > 0.0f) {
          const Eigen::Vector3f hit = p + t * rig.sun_direction - w.centre;
          if (std::abs(hit.dot(w.along)) <= w.half_width && std::abs(hit.y()) <= w.half_height &&
              !casters.blocked(p, rig.sun_direction, t)) {
            light += rig.sun_rgb * sun_cosine;
          }
        }
      }
      // The sky through the window: a small area light at its centre.
      to = w.centre - p;
      d = to.norm();
      if (d > 1e-4f) {
        to /= d;
        const float cosine = nrm.dot(to), facing = -w.inward.dot(to);
        if (cosine > 0.0f && facing > 0.0f && !casters.blocked(p, to, d)) {
          light += rig.sky_rgb * (cosine * facing * window_area / (window_area + d * d));
        }
      }
    }
    mesh.vertex_light[v] = light * rig.exposure;
  }
}

}  // namespace aos::sim
