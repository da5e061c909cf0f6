#pragma once
// The IoU algorithm shared by box_iou_fast (S = double) and box_iou_exact (S = mpq_class).
// Private to geometry/: not a public header. See box_iou.h for the method.
//
// Input is box B in the normalised frame of box A (where A = [-1,1]^3):
//   B = { c + M u : u in [-1,1]^3 }.
// Output is 3 * vol(A ∩ B) in that frame, from the divergence theorem with the origin
// (A's centre) as reference point: sum over boundary faces of height * area.
//
// `Tol` supplies the comparisons: exactly zero for the exact method, relative tolerance
// for the fast one (negligible_against, equal, and beyond(x, y): x > y by more than the
// tolerance, used by the face rejections so that a face touching the other box's span,
// e.g. a shared face, is never dropped by rounding). Coplanarity of a B face with an A face is decided once and used by
// both face loops, so a shared face is counted exactly once (same outward normal) or
// twice with opposite signs (touching faces, which cancel).

#include <array>
#include <utility>

namespace aos::geometry::internal {

template <typename S>
struct Polygon2 {
  static constexpr int kCapacity = 16;  // a square clipped by 6 half-planes: <= 10
  std::array<S, kCapacity> u;
  std::array<S, kCapacity> v;
  int n = 0;
};

// Slab -bound <= a*u + b*v + q <= bound in a face's [-1,1]^2 coordinates.
template <typename S>
struct Slab2 {
  S a, b, q, bound;
  bool skip = false;  // coplanar with the face: imposes nothing
};

template <typename S>
struct IouScratch {
  Polygon2<S> polygon, clipped, extra;
  std::array<Slab2<S>, 3> slabs;
  S distance_prev, distance_cur, t, reach, area, volume3, tmp;
};

// out = part of in where a*u + b*v + q <= bound.
template <typename S>
void clip_half_plane(const Polygon2<S>& in, const S& a, const S& b, const S& q,
                     const S& bound, Polygon2<S>& out, IouScratch<S>& w) {
  out.n = 0;
  if (in.n == 0) return;
  int prev = in.n - 1;
  w.distance_prev = a * in.u[prev] + b * in.v[prev] + q - bound;
  for (int i = 0; i < in.n; ++i) {
    w.distance_cur = a * in.u[i] + b * in.v[i] + q - bound;
    const bool prev_in = w.distance_prev <= 0;
    const bool cur_in = w.distance_cur <= 0;
    if (prev_in != cur_in) {
      w.t = w.distance_prev / (w.distance_prev - w.distance_cur);
      out.u[out.n] = in.u[prev] + w.t * (in.u[i] - in.u[prev]);
      out.v[out.n] = in.v[prev] + w.t * (in.v[i] - in.v[prev]);
      ++out.n;
    }
    if (cur_in) {
      out.u[out.n] = in.u[i];
      out.v[out.n] = in.v[i];
      ++out.n;
    }
    prev = i;
    w.distance_prev = w.distance_cur;
  }
}

// Generic slab clip: two Sutherland-Hodgman passes, in -> w.extra -> out.
template <typename S>
void clip_slab(Slab2<S>& slab, const Polygon2<S>& in, Polygon2<S>& out, IouScratch<S>& w) {
  clip_half_plane(in, slab.a, slab.b, slab.q, slab.bound, w.extra, w);
  slab.a = -slab.a, slab.b = -slab.b, slab.q = -slab.q;
  clip_half_plane(w.extra, slab.a, slab.b, slab.q, slab.bound, out, w);
}

// Double slab clip in one pass: each edge may leave through either side of the band
// -bound <= a*u + b*v + q <= bound, so up to two crossings are emitted in travel order.
inline void clip_slab(Slab2<double>& slab, const Polygon2<double>& in, Polygon2<double>& out,
                      IouScratch<double>&) {
  const double lo = -slab.bound - slab.q, hi = slab.bound - slab.q;  // band on a*u + b*v
  int m = 0;
  double pu = in.u[in.n - 1], pv = in.v[in.n - 1];
  double pd = slab.a * pu + slab.b * pv;
  for (int i = 0; i < in.n; ++i) {
    const double cu = in.u[i], cv = in.v[i];
    const double cd = slab.a * cu + slab.b * cv;
    const bool p_below = pd < lo, c_below = cd < lo;
    const bool p_above = pd > hi, c_above = cd > hi;
    const bool cross_lo = p_below != c_below, cross_hi = p_above != c_above;
    if (cross_lo | cross_hi) {
      const double inv = 1.0 / (cd - pd);
      const double du = cu - pu, dv = cv - pv;
      if (cross_lo && cross_hi) {  // through the whole band: order by direction
        const double first = pd < cd ? lo : hi, second = pd < cd ? hi : lo;
        const double t1 = (first - pd) * inv, t2 = (second - pd) * inv;
        out.u[m] = pu + t1 * du, out.v[m] = pv + t1 * dv, ++m;
        out.u[m] = pu + t2 * du, out.v[m] = pv + t2 * dv, ++m;
      } else {
        const double t = ((cross_lo ? lo : hi) - pd) * inv;
        out.u[m] = pu + t * du, out.v[m] = pv + t * dv, ++m;
      }
    }
    if (!c_below && !c_above) out.u[m] = cu, out.v[m] = cv, ++m;
    pu = cu, pv = cv, pd = cd;
  }
  out.n = m;
}

// w.area = area of [-1,1]^2 within w.slabs.
template <typename S>
void clipped_square_area(IouScratch<S>& w) {
  bool needs_clip[3] = {false, false, false};
  bool any = false;
  for (int s = 0; s < 3; ++s) {
    const Slab2<S>& slab = w.slabs[s];
    if (slab.skip) continue;
    w.reach = abs(slab.a) + abs(slab.b);  // a*u + b*v ranges over q -+ reach
    if (slab.q - w.reach > slab.bound || slab.q + w.reach < -slab.bound) {
      w.area = 0;
      return;
    }
    if (slab.q + w.reach > slab.bound || slab.q - w.reach < -slab.bound) {
      needs_clip[s] = true;
      any = true;
    }
  }
  if (!any) {
    w.area = 4;
    return;
  }
  Polygon2<S>* p = &w.polygon;
  Polygon2<S>* other = &w.clipped;
  p->n = 4;
  p->u[0] = -1, p->v[0] = -1;
  p->u[1] = 1, p->v[1] = -1;
  p->u[2] = 1, p->v[2] = 1;
  p->u[3] = -1, p->v[3] = 1;
  for (int s = 0; s < 3; ++s) {
    if (!needs_clip[s]) continue;
    clip_slab(w.slabs[s], *p, *other, w);
    std::swap(p, other);
    if (p->n == 0) {
      w.area = 0;
      return;
    }
  }
  w.area = 0;
  for (int i = 0, j = p->n - 1; i < p->n; j = i++) {
    w.area += p->u[j] * p->v[i] - p->u[i] * p->v[j];
  }
  w.area /= 2;
  if (w.area < 0) w.area = 0;  // only reachable through rounding in the fast method
}

// B's face planes in A's normalised frame: B = {x : |N_g . (x - c)| <= det},
// N_g = sign(det M) * (m_{g+1} x m_{g+2}) (the rows of det * M^{-1}), det = |det M|.
template <typename S>
struct FacePlanes {
  S normal[3][3];  // normal[g][axis]
  S det;
  S n_dot_c[3];
};

template <typename S>
void face_planes(const S (&m)[3][3], const S (&c)[3], FacePlanes<S>& f) {
  for (int g = 0; g < 3; ++g) {
    const int p = (g + 1) % 3, r = (g + 2) % 3;
    for (int axis = 0; axis < 3; ++axis) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      f.normal[g][axis] = m[a1][p] * m[a2][r] - m[a2][p] * m[a1][r];
    }
  }
  f.det = m[0][0] * f.normal[0][0] + m[1][0] * f.normal[0][1] + m[2][0] * f.normal[0][2];
  if (f.det < 0) {
    for (auto& row : f.normal)
      for (auto& x : row) x = -x;
    f.det = -f.det;
  }
  for (int g = 0; g < 3; ++g) {
    f.n_dot_c[g] = f.normal[g][0] * c[0] + f.normal[g][1] * c[1] + f.normal[g][2] * c[2];
  }
}

// Faces of B lying in a plane of A, decided once for every face loop.
// plane_side[g][ti][k] = s if B's face (g, t = 2 ti - 1) lies in A's plane x_k = s, else 0;
// same_normal[g][ti]: that shared face also has A's outward normal.
struct SharedPlanes {
  int plane_side[3][2][3] = {};
  bool same_normal[3][2] = {};
};

template <typename S, typename Tol>
void find_shared_planes(const FacePlanes<S>& f, SharedPlanes& shared, S& tmp) {
  for (int g = 0; g < 3; ++g) {
    for (int k = 0; k < 3; ++k) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      if (!Tol::negligible_against(f.normal[g][i], f.normal[g][j], f.normal[g][k])) continue;
      for (int ti = 0; ti < 2; ++ti) {
        const int t = ti == 0 ? -1 : 1;
        // Face (g, t) is the plane N_g . x = N_g . c + t det, i.e. x_k N_gk = that.
        if (t == 1) tmp = f.n_dot_c[g] + f.det;
        else tmp = f.n_dot_c[g] - f.det;
        for (const int s : {-1, 1}) {
          const bool on_plane = s == 1 ? Tol::equal(tmp, f.normal[g][k])
                                       : Tol::equal(tmp, -f.normal[g][k]);
          if (!on_plane) continue;
          shared.plane_side[g][ti][k] = s;
          shared.same_normal[g][ti] = ((t > 0) == (f.normal[g][k] > 0)) == (s > 0);
        }
      }
    }
  }
}

// Returns 3 * vol(A ∩ B) in A's normalised frame in w.volume3; det_abs = |det M|.
// m[row][col], c[row].
template <typename S, typename Tol>
void intersection_volume3(const S (&m)[3][3], const S (&c)[3], IouScratch<S>& w,
                          S& det_abs) {
  FacePlanes<S> planes;
  face_planes(m, c, planes);
  const auto& normal = planes.normal;
  const auto& n_dot_c = planes.n_dot_c;
  const S& det = planes.det;
  det_abs = det;
  SharedPlanes shared;
  find_shared_planes<S, Tol>(planes, shared, w.tmp);
  const auto& plane_side = shared.plane_side;
  const auto& same_normal = shared.same_normal;

  w.volume3 = 0;
  // Faces of A: x_k = s, coordinates (x_i, x_j); height 1, area factor 1.
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    // B spans c_k -+ extent along x_k; a face plane outside that span misses B.
    const S extent = abs(m[k][0]) + abs(m[k][1]) + abs(m[k][2]);
    for (const int s : {-1, 1}) {
      if (Tol::beyond(c[k] - extent, s) || Tol::beyond(s, c[k] + extent)) continue;
      for (int g = 0; g < 3; ++g) {
        Slab2<S>& slab = w.slabs[g];
        slab.a = normal[g][i];
        slab.b = normal[g][j];
        slab.q = normal[g][k];
        if (s == -1) slab.q = -slab.q;
        slab.q -= n_dot_c[g];
        slab.bound = det;
        slab.skip = plane_side[g][0][k] == s || plane_side[g][1][k] == s;
      }
      clipped_square_area(w);
      w.volume3 += w.area;
    }
  }
  // Faces of B: x = c + t m_g + u m_p + v m_r; A's slabs |x_axis| <= 1; the height times
  // area factor of face (g, t) is det + t * (N_g . c).
  for (int g = 0; g < 3; ++g) {
    const int p = (g + 1) % 3, r = (g + 2) % 3;
    // A spans -+ sum |N_g| along N_g; a face plane outside that span misses A.
    const S extent = abs(normal[g][0]) + abs(normal[g][1]) + abs(normal[g][2]);
    for (int ti = 0; ti < 2; ++ti) {
      const int t = ti == 0 ? -1 : 1;
      if (same_normal[g][ti]) continue;  // counted as A's face
      if (t == 1) w.tmp = n_dot_c[g] + det;
      else w.tmp = n_dot_c[g] - det;
      if (Tol::beyond(w.tmp, extent) || Tol::beyond(-extent, w.tmp)) continue;
      for (int axis = 0; axis < 3; ++axis) {
        Slab2<S>& slab = w.slabs[axis];
        slab.a = m[axis][p];
        slab.b = m[axis][r];
        if (t == 1) slab.q = c[axis] + m[axis][g];
        else slab.q = c[axis] - m[axis][g];
        slab.bound = 1;
        slab.skip = plane_side[g][ti][axis] != 0;
      }
      clipped_square_area(w);
      if (w.area > 0) {
        if (t == 1) w.tmp = det + n_dot_c[g];
        else w.tmp = det - n_dot_c[g];
        w.volume3 += w.area * w.tmp;
      }
    }
  }
}

}  // namespace aos::geometry::internal
