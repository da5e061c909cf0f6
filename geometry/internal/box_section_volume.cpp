#include "geometry/internal/box_section_volume.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "geometry/internal/box_iou_core.h"
#include "geometry/internal/box_section_table.h"
#include "geometry/internal/double_tolerance.h"

namespace aos::geometry::internal {

namespace {

// A hexagon clipped by four half-planes has at most 10 vertices.
constexpr int kPolygonCapacity = 12;
using Polygon = double[kPolygonCapacity][2];

// Sign of u_g at vertex v (bit g set: +1).
constexpr double vertex_sign(int v, int g) { return ((v >> g) & 1) != 0 ? 1.0 : -1.0; }

// Keeps the part of polygon `in` where kSign * coordinate[kAxis] <= 1. Branch-free: the
// crossing point and the vertex are always written and the output index advances only
// when they belong to the result (inside/outside flips are unpredictable, and a
// mispredicted branch costs more than the arithmetic). `out` holds n + 2 vertices.
template <int kAxis, int kSign>
int clip_to_bound(const double (*in)[2], int n, double (*out)[2]) {
  constexpr int kOther = 1 - kAxis;
  constexpr double kBound = kSign;
  int m = 0;
  const double* prev = in[n - 1];
  double prev_d = kBound * prev[kAxis] - 1.0;
  for (int i = 0; i < n; ++i) {
    const double* cur = in[i];
    const double cur_d = kBound * cur[kAxis] - 1.0;
    const bool prev_in = prev_d <= 0.0, cur_in = cur_d <= 0.0;
    const double denominator = prev_d - cur_d;
    // Only used when the signs differ, and then the denominator is nonzero.
    const double t = prev_d / (denominator != 0.0 ? denominator : 1.0);
    out[m][kAxis] = kBound;
    out[m][kOther] = prev[kOther] + t * (cur[kOther] - prev[kOther]);
    m += prev_in != cur_in;
    out[m][0] = cur[0];
    out[m][1] = cur[1];
    m += cur_in;
    prev = cur;
    prev_d = cur_d;
  }
  return m;
}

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

// Area of a convex polygon (either orientation) within the square [-1,1]^2. Only the
// sides the polygon's bounding box crosses are clipped.
[[gnu::always_inline]] inline double area_within_square(FacePolygon& polygon, Polygon& scratch) {
  const double* lo = polygon.lo;
  const double* hi = polygon.hi;
  if (lo[0] >= 1.0 || hi[0] <= -1.0 || lo[1] >= 1.0 || hi[1] <= -1.0) return 0.0;
  int n = polygon.n;
  double(*cur)[2] = polygon.vertex;
  double(*other)[2] = scratch;
  if (hi[0] > 1.0) n = clip_to_bound<0, 1>(cur, n, other), std::swap(cur, other);
  if (lo[0] < -1.0 && n > 0) n = clip_to_bound<0, -1>(cur, n, other), std::swap(cur, other);
  if (hi[1] > 1.0 && n > 0) n = clip_to_bound<1, 1>(cur, n, other), std::swap(cur, other);
  if (lo[1] < -1.0 && n > 0) n = clip_to_bound<1, -1>(cur, n, other), std::swap(cur, other);
  double twice_area = 0.0;
  for (int i = 0, j = n - 1; i < n; j = i++) {
    twice_area += cur[j][0] * cur[i][1] - cur[i][0] * cur[j][1];
  }
  return 0.5 * std::abs(twice_area);
}

// Cross-section of the parallelepiped with vertices `p` by the plane coordinate[k] = s,
// in coordinates (k + 1, k + 2) mod 3; `outside` = vertices with s * p[v][k] > 1.
// Returns false for a split no plane makes.
[[gnu::always_inline]] inline bool cross_section(const double (&p)[8][3], int k, double s,
                                                 unsigned outside, FacePolygon& polygon) {
  const SectionEdges& edges = kSectionTable[outside];
  if (!edges.valid) return false;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  polygon.start();
  for (int e = 0; e < edges.count; ++e) {
    const double* in = p[edges.inside[e]];
    const double* out = p[edges.outside[e]];
    const double d_in = s * in[k] - 1.0;    // <= 0
    const double d_out = s * out[k] - 1.0;  // > 0
    const double t = d_in / (d_in - d_out);
    polygon.add(in[i] + t * (out[i] - in[i]), in[j] + t * (out[j] - in[j]));
  }
  return true;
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

bool section_volume3(const double (&m)[3][3], const double (&c)[3], double& volume3) {
  // B's vertices in A's frame; A = [-1,1]^3.
  double b_in_a[8][3];
  for (int v = 0; v < 8; ++v) {
    const double s0 = vertex_sign(v, 0), s1 = vertex_sign(v, 1), s2 = vertex_sign(v, 2);
    for (int axis = 0; axis < 3; ++axis) {
      b_in_a[v][axis] = c[axis] + s0 * m[axis][0] + s1 * m[axis][1] + s2 * m[axis][2];
    }
  }
  const PlaneMasks b_masks = plane_masks(b_in_a);
  FacePlanes<double> planes;
  face_planes(m, c, planes);
  if (b_masks.separated()) {
    volume3 = 0.0;
    return true;
  }
  if (b_masks.none_beyond()) {  // B inside A: 3 * 8 det
    volume3 = 24.0 * planes.det;
    return true;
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
    return true;
  }
  if (a_masks.none_beyond()) {  // A inside B: 3 * 8
    volume3 = 24.0;
    return true;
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
          return true;
        }
        shared_face[k][s > 0 ? 1 : 0] = 2 * g + ti;
      }
    }
  }

  FacePolygon polygon;
  Polygon scratch;
  double sum = 0.0;
  // Faces of A (height 1): A's face square intersected with B's cross-section.
  for (int k = 0; k < 3; ++k) {
    for (int side = 0; side < 2; ++side) {
      const double s = side == 1 ? 1.0 : -1.0;
      if (const int face = shared_face[k][side]; face >= 0) {
        face_polygon(b_in_a, face / 2, face % 2, k, polygon);
      } else {
        const unsigned outside = side == 1 ? b_masks.above[k] : b_masks.below[k];
        if (outside == 0u) continue;  // B does not reach this plane
        if (!cross_section(b_in_a, k, s, outside, polygon)) return false;
      }
      sum += area_within_square(polygon, scratch);
    }
  }
  // Faces of B: in B's normalised coordinates, weighted by height * area factor
  // det + t (N_g . c) (see box_iou_core.h).
  for (int g = 0; g < 3; ++g) {
    for (int side = 0; side < 2; ++side) {
      const int* on_plane = shared.plane_side[g][side];
      if (on_plane[0] != 0 || on_plane[1] != 0 || on_plane[2] != 0) continue;  // A's face
      const unsigned outside = side == 1 ? a_masks.above[g] : a_masks.below[g];
      if (outside == 0u) continue;  // A does not reach this plane
      const double t = side == 1 ? 1.0 : -1.0;
      if (!cross_section(a_in_b, g, t, outside, polygon)) return false;
      const double area = area_within_square(polygon, scratch);
      sum += area * (planes.det + t * planes.n_dot_c[g]);
    }
  }
  volume3 = sum;
  return true;
}

}  // namespace aos::geometry::internal
