#include "geometry/internal/box_section_volume.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "geometry/internal/box_iou_core.h"
#include "geometry/internal/box_section_table.h"
#include "geometry/internal/double_tolerance.h"

namespace aos::geometry::internal {

namespace {

// A band walk emits at most two points per edge (two crossings, or a crossing and the
// vertex), so a cross-section (at most a hexagon) clipped to one band has at most 12
// vertices, even when rounding makes it slightly non-convex.
constexpr int kPolygonCapacity = 12;
static_assert(kPolygonCapacity >= 2 * 6);
using Polygon = double[kPolygonCapacity][2];

// Sign of u_g at vertex v (bit g set: +1).
constexpr double vertex_sign(int v, int g) { return ((v >> g) & 1) != 0 ? 1.0 : -1.0; }

// Walks the boundary of polygon `in` clipped to the band -1 <= coordinate[kAxis] <= 1
// and hands each vertex of the result, in order, to emit(u, v). An edge may cross both
// sides of the band; its crossings are emitted in travel order.
template <int kAxis, typename Emit>
[[gnu::always_inline]] inline void walk_band(const double (*in)[2], int n, Emit&& emit) {
  constexpr int kOther = 1 - kAxis;
  const double* prev = in[n - 1];
  for (int i = 0; i < n; ++i) {
    const double* cur = in[i];
    const double pa = prev[kAxis], ca = cur[kAxis];
    const bool p_below = pa < -1.0, c_below = ca < -1.0;
    const bool p_above = pa > 1.0, c_above = ca > 1.0;
    const bool cross_lo = p_below != c_below, cross_hi = p_above != c_above;
    if (cross_lo | cross_hi) {
      const double slope = (cur[kOther] - prev[kOther]) / (ca - pa);
      auto crossing = [&](double bound) {
        const double other = prev[kOther] + (bound - pa) * slope;
        if constexpr (kAxis == 0) emit(bound, other);
        else emit(other, bound);
      };
      if (cross_lo && cross_hi) {  // through the whole band
        crossing(pa < ca ? -1.0 : 1.0);
        crossing(pa < ca ? 1.0 : -1.0);
      } else {
        crossing(cross_lo ? -1.0 : 1.0);
      }
    }
    if (!c_below && !c_above) emit(cur[0], cur[1]);
    prev = cur;
  }
}

// Twice the signed area of a vertex sequence, accumulated as it is emitted.
struct ShoelaceSum {
  double sum = 0.0;
  double first_u = 0.0, first_v = 0.0, last_u = 0.0, last_v = 0.0;
  bool any = false;
  void operator()(double u, double v) {
    if (any) {
      sum += last_u * v - u * last_v;
    } else {
      first_u = u, first_v = v, any = true;
    }
    last_u = u, last_v = v;
  }
  double twice_area() const { return any ? sum + last_u * first_v - first_u * last_v : 0.0; }
};

// A face polygon with its bounding box, filled as the vertices are made.
struct FacePolygon {
  Polygon vertex;
  int n = 0;
  double lo[2], hi[2];

  void start() {
    n = 0;
    lo[0] = lo[1] = std::numeric_limits<double>::infinity();
    hi[0] = hi[1] = -std::numeric_limits<double>::infinity();
  }
  void add(double u, double v) {
    vertex[n][0] = u, vertex[n][1] = v, ++n;
    lo[0] = std::min(lo[0], u), hi[0] = std::max(hi[0], u);
    lo[1] = std::min(lo[1], v), hi[1] = std::max(hi[1], v);
  }
};

// Area of a convex polygon (either orientation) within the square [-1,1]^2: clipped to
// the u band and then the v band, only where the bounding box leaves the square, the
// last walk summing the area without storing the polygon.
[[gnu::always_inline]] inline double area_within_square(FacePolygon& polygon, Polygon& scratch) {
  const double* lo = polygon.lo;
  const double* hi = polygon.hi;
  if (lo[0] >= 1.0 || hi[0] <= -1.0 || lo[1] >= 1.0 || hi[1] <= -1.0) return 0.0;
  const bool clip_u = hi[0] > 1.0 || lo[0] < -1.0;
  const bool clip_v = hi[1] > 1.0 || lo[1] < -1.0;
  ShoelaceSum shoelace;
  if (clip_u && clip_v) {
    int m = 0;
    walk_band<0>(polygon.vertex, polygon.n, [&](double u, double v) {
      scratch[m][0] = u, scratch[m][1] = v, ++m;
    });
    if (m > 0) walk_band<1>(scratch, m, shoelace);
  } else if (clip_u) {
    walk_band<0>(polygon.vertex, polygon.n, shoelace);
  } else if (clip_v) {
    walk_band<1>(polygon.vertex, polygon.n, shoelace);
  } else {
    for (int i = 0; i < polygon.n; ++i) shoelace(polygon.vertex[i][0], polygon.vertex[i][1]);
  }
  return 0.5 * std::abs(shoelace.twice_area());
}

// Cross-section of the parallelepiped with vertices `p` by the plane coordinate[k] = s,
// in coordinates (k + 1, k + 2) mod 3; `outside` = vertices with s * p[v][k] > 1.
[[gnu::always_inline]] inline SectionStatus cross_section(const double (&p)[8][3], int k, double s,
                                                          unsigned outside, FacePolygon& polygon) {
  const SectionEdges& edges = kSectionTable[outside];
  if (!edges.valid) return SectionStatus::kInvalidSplit;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  polygon.start();
  for (int e = 0; e < edges.count; ++e) {
    const double* in = p[edges.inside[e]];
    const double* out = p[edges.outside[e]];
    const double d_in = s * in[k] - 1.0;    // <= 0
    const double d_out = s * out[k] - 1.0;  // > 0
    if (d_out - d_in <= 2.0 * kNearCoplanarBand) return SectionStatus::kNearCoplanar;
    const double t = d_in / (d_in - d_out);
    polygon.add(in[i] + t * (out[i] - in[i]), in[j] + t * (out[j] - in[j]));
  }
  return SectionStatus::kDone;
}

// Vertices of B's face (g, side) in coordinates (k + 1, k + 2) mod 3, in cyclic order.
void face_polygon(const double (&p)[8][3], int g, int side, int k, FacePolygon& polygon) {
  const std::array<int, 4> cycle = cube_face_cycle(2 * g + side);
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  polygon.start();
  for (int c = 0; c < 4; ++c) polygon.add(p[cycle[c]][i], p[cycle[c]][j]);
}

// Bit masks of the vertices beyond each plane coordinate[k] = +1 (above) and -1 (below).
struct PlaneMasks {
  unsigned above[3] = {0, 0, 0};
  unsigned below[3] = {0, 0, 0};
  bool separated() const {
    for (int k = 0; k < 3; ++k) {
      if (above[k] == 255u || below[k] == 255u) return true;
    }
    return false;
  }
  bool none_beyond() const {
    return (above[0] | above[1] | above[2] | below[0] | below[1] | below[2]) == 0u;
  }
};

PlaneMasks plane_masks(const double (&p)[8][3]) {
  PlaneMasks masks;
  for (int v = 0; v < 8; ++v) {
    for (int k = 0; k < 3; ++k) {
      masks.above[k] |= static_cast<unsigned>(p[v][k] > 1.0) << v;
      masks.below[k] |= static_cast<unsigned>(p[v][k] < -1.0) << v;
    }
  }
  return masks;
}

}  // namespace

void normalised_frame(const OrientedBox& a, const OrientedBox& b, double (&m)[3][3],
                      double (&c)[3]) {
  const Eigen::Matrix3d ma_inv =
      (0.5 * a.size).cwiseInverse().asDiagonal() * a.rotation.inverse();
  const Eigen::Matrix3d m_eigen = ma_inv * b.rotation * (0.5 * b.size).asDiagonal();
  const Eigen::Vector3d c_eigen = ma_inv * (b.center - a.center);
  for (int r = 0; r < 3; ++r) {
    c[r] = c_eigen[r];
    for (int k = 0; k < 3; ++k) m[r][k] = m_eigen(r, k);
  }
}

SectionStatus section_volume3(const double (&m)[3][3], const double (&c)[3], double& volume3) {
  // B's vertices in A's frame; A = [-1,1]^3.
  double b_in_a[8][3];
  for (int v = 0; v < 8; ++v) {
    const double s0 = vertex_sign(v, 0), s1 = vertex_sign(v, 1), s2 = vertex_sign(v, 2);
    for (int axis = 0; axis < 3; ++axis) {
      b_in_a[v][axis] = c[axis] + s0 * m[axis][0] + s1 * m[axis][1] + s2 * m[axis][2];
    }
  }
  const PlaneMasks b_masks = plane_masks(b_in_a);
  if (b_masks.separated()) {
    volume3 = 0.0;
    return SectionStatus::kDone;
  }
  FacePlanes<double> planes;
  face_planes(m, c, planes);
  if (b_masks.none_beyond()) {  // B inside A: 3 * 8 det
    volume3 = 24.0 * planes.det;
    return SectionStatus::kDone;
  }
  // A's vertices in B's normalised frame: y_g = (N_g . x - N_g . c) / det.
  const double inv_det = 1.0 / planes.det;
  double a_in_b[8][3];
  for (int v = 0; v < 8; ++v) {
    const double s0 = vertex_sign(v, 0), s1 = vertex_sign(v, 1), s2 = vertex_sign(v, 2);
    for (int g = 0; g < 3; ++g) {
      const double* n = planes.normal[g];
      a_in_b[v][g] = (s0 * n[0] + s1 * n[1] + s2 * n[2] - planes.n_dot_c[g]) * inv_det;
    }
  }
  const PlaneMasks a_masks = plane_masks(a_in_b);
  if (a_masks.separated()) {
    volume3 = 0.0;
    return SectionStatus::kDone;
  }
  if (a_masks.none_beyond()) {  // A inside B: 3 * 8
    volume3 = 24.0;
    return SectionStatus::kDone;
  }

  SharedPlanes shared;
  double tmp = 0.0;
  find_shared_planes<double, DoubleTolerance>(planes, shared, tmp);
  // The face of A shared with a same-normal face of B, per plane; a shared face with
  // opposite normals means the boxes only touch.
  int shared_face[3][2] = {{-1, -1}, {-1, -1}, {-1, -1}};  // [k][s > 0] = 2 g + ti
  for (int g = 0; g < 3; ++g) {
    for (int ti = 0; ti < 2; ++ti) {
      for (int k = 0; k < 3; ++k) {
        const int s = shared.plane_side[g][ti][k];
        if (s == 0) continue;
        if (!shared.same_normal[g][ti]) {
          volume3 = 0.0;
          return SectionStatus::kDone;
        }
        shared_face[k][s > 0 ? 1 : 0] = 2 * g + ti;
      }
    }
  }

  // Divergence theorem about a corner r of A: 3 vol = sum over the boundary faces of
  // ((x - r) . n) * area. A's three faces through r add nothing, so r is put on the side
  // of each axis that B cuts (when B cuts only one), and at most three faces of A remain.
  double r[3];
  for (int k = 0; k < 3; ++k) {
    r[k] = b_masks.above[k] != 0u || shared_face[k][1] >= 0 ? 1.0 : -1.0;
  }
  FacePolygon polygon;
  Polygon scratch;
  double sum = 0.0;
  // Faces of A opposite r (height 2): A's face square intersected with B's cross-section.
  for (int k = 0; k < 3; ++k) {
    const int side = r[k] > 0.0 ? 0 : 1;
    const double s = side == 1 ? 1.0 : -1.0;
    if (const int face = shared_face[k][side]; face >= 0) {
      face_polygon(b_in_a, face / 2, face % 2, k, polygon);
    } else {
      const unsigned outside = side == 1 ? b_masks.above[k] : b_masks.below[k];
      if (outside == 0u) continue;  // B does not reach this plane
      if (const SectionStatus status = cross_section(b_in_a, k, s, outside, polygon); status != SectionStatus::kDone) {
        return status;
      }
    }
    sum += 2.0 * area_within_square(polygon, scratch);
  }
  // Faces of B, in B's normalised coordinates (u, v) of the face x = c + t m_g + u m_p +
  // v m_r: the height times the area factor |m_p x m_r| is det + t N_g . (c - r).
  for (int g = 0; g < 3; ++g) {
    const double* n = planes.normal[g];
    const double n_dot_offset = planes.n_dot_c[g] - (n[0] * r[0] + n[1] * r[1] + n[2] * r[2]);
    for (int side = 0; side < 2; ++side) {
      const int* on_plane = shared.plane_side[g][side];
      if (on_plane[0] != 0 || on_plane[1] != 0 || on_plane[2] != 0) continue;  // A's face
      const unsigned outside = side == 1 ? a_masks.above[g] : a_masks.below[g];
      if (outside == 0u) continue;  // A does not reach this plane
      const double t = side == 1 ? 1.0 : -1.0;
      if (const SectionStatus status = cross_section(a_in_b, g, t, outside, polygon); status != SectionStatus::kDone) {
        return status;
      }
      sum += area_within_square(polygon, scratch) * (planes.det + t * n_dot_offset);
    }
  }
  volume3 = sum;
  return SectionStatus::kDone;
}

}  // namespace aos::geometry::internal
