// Exact IoU of two oriented boxes, fast enough for evaluation (~10k pairs/s).
//
// The algorithm is the one of box_iou.h, arranged so that exact arithmetic stays cheap:
//  1. Every input double is a dyadic rational, so after one common power-of-two scaling
//     (2^-Emin) the half-extent matrices M_A, M_B and the centre offset are integers.
//     Nothing is normalised: B's slabs, A's slabs, face weights are integer expressions.
//  2. Each face is [-1,1]^2 clipped by integer lines a*u + b*v + e <= 0. A polygon vertex
//     is kept symbolically as the crossing of two of those lines, its homogeneous
//     coordinates (U, V, W) = line1 x line2, so coordinates never grow clip after clip.
//  3. Inside/outside tests run in double with a rigorous error bound and fall back to the
//     exact integer sign only when the bound cannot decide (near-degenerate cases).
//  4. The volume 3V = sum_f w_f * area_f is evaluated in 256-bit MPFR with an error bound;
//     when the bound proves which double is nearest, that is the answer, otherwise the
//     same sum is redone in GMP rationals (rare: touching faces, zero volumes, ties).
// The tests hold this to the plain rational reference (box_iou_exact_reference) bit for
// bit on thousands of pairs.
#include <gmpxx.h>
#include <mpfr.h>

#include <array>
#include <climits>
#include <cmath>

#include "geometry/box_iou.h"
#include "geometry/internal/exact_rounding.h"

namespace aos::geometry {

namespace {

constexpr mpfr_prec_t kPrecision = 256;
constexpr long kErrorExponent = -240;  // bound 2^-240 * magnitude: 2^16 ulps of slack

// ---------------------------------------------------------------------------------------
// Exact integer set-up.

struct Dyadic {
  mpz_class mantissa;  // value = mantissa * 2^exponent
  long exponent = LONG_MAX;  // LONG_MAX for zero
};

Dyadic to_dyadic(double x) {
  Dyadic d;
  if (x == 0.0) return d;
  int e = 0;
  const double f = std::frexp(x, &e);  // x = f * 2^e, 0.5 <= |f| < 1
  d.mantissa = std::ldexp(f, 53);      // an exact integer
  d.exponent = e - 53;
  return d;
}

Dyadic product_half(double x, double y) {  // x * y / 2
  Dyadic dx = to_dyadic(x), dy = to_dyadic(y), d;
  if (dx.exponent == LONG_MAX || dy.exponent == LONG_MAX) return d;
  d.mantissa = dx.mantissa * dy.mantissa;
  d.exponent = dx.exponent + dy.exponent - 1;
  return d;
}

void scale_to_integer(const Dyadic& d, long min_exponent, mpz_class& out) {
  if (d.exponent == LONG_MAX) {
    out = 0;
    return;
  }
  mpz_mul_2exp(out.get_mpz_t(), d.mantissa.get_mpz_t(),
               static_cast<mp_bitcnt_t>(d.exponent - min_exponent));
}

// A box in the common integer frame: p = c + M u, u in [-1,1]^3, slabs
// |N_g . (p - c)| <= det with N_g = sign * (m_{g+1} x m_{g+2}), det > 0.
struct IntegerBox {
  mpz_class m[3][3];       // m[row][col]
  mpz_class c[3];
  mpz_class normal[3][3];  // normal[g][axis]
  mpz_class det;
};

void finish_box(IntegerBox& box) {
  for (int g = 0; g < 3; ++g) {
    const int p = (g + 1) % 3, r = (g + 2) % 3;
    for (int axis = 0; axis < 3; ++axis) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      box.normal[g][axis] = box.m[a1][p] * box.m[a2][r] - box.m[a2][p] * box.m[a1][r];
    }
  }
  box.det = box.m[0][0] * box.normal[0][0] + box.m[1][0] * box.normal[0][1] +
            box.m[2][0] * box.normal[0][2];
  if (sgn(box.det) < 0) {
    for (auto& row : box.normal)
      for (auto& x : row) x = -x;
    box.det = -box.det;
  }
}

// ---------------------------------------------------------------------------------------
// Faces: [-1,1]^2 clipped by integer lines, vertices kept as crossings of two lines.

struct Line {
  mpz_class a, b, e;       // a*u + b*v + e <= 0, homogeneous: a*U + b*V + e*W <= 0
  double ad, bd, ed;       // the same line scaled into [-1, 1] (positive factor)
};

void finish_line(Line& line) {
  long emax = LONG_MIN;
  for (const mpz_class* x : {&line.a, &line.b, &line.e}) {
    if (sgn(*x) != 0) emax = std::max(emax, static_cast<long>(mpz_sizeinbase(x->get_mpz_t(), 2)));
  }
  auto scaled = [emax](const mpz_class& x) {
    if (sgn(x) == 0) return 0.0;
    long exp = 0;
    const double mant = mpz_get_d_2exp(&exp, x.get_mpz_t());
    return std::ldexp(mant, static_cast<int>(exp - emax));
  };
  line.ad = scaled(line.a);
  line.bd = scaled(line.b);
  line.ed = scaled(line.e);
}

struct Vertex {
  mpz_class U, V, W;  // W > 0; the point is (U/W, V/W)
  double u = 0, v = 0;
  int out = 0;        // index of the line the edge leaving this vertex lies on
};

double ratio(const mpz_class& num, const mpz_class& den) {
  if (sgn(num) == 0) return 0.0;
  long en = 0, ed = 0;
  const double mn = mpz_get_d_2exp(&en, num.get_mpz_t());
  const double md = mpz_get_d_2exp(&ed, den.get_mpz_t());
  return std::ldexp(mn / md, static_cast<int>(en - ed));
}

constexpr int kMaxLines = 10;     // 4 square edges + 6 slab half-planes
constexpr int kMaxVertices = 16;  // a convex polygon from 10 half-planes has <= 10

struct FaceWorkspace {
  std::array<Line, kMaxLines> lines;
  int line_count = 0;
  std::array<Vertex, kMaxVertices> poly, next;
  int n = 0;
  mpz_class tmp;
};

// True when vertex x satisfies line l (on the line counts as inside).
bool inside(const Vertex& x, const Line& l, mpz_class& tmp) {
  const double du = l.ad * x.u, dv = l.bd * x.v;
  const double d = du + dv + l.ed;
  const double bound = 1e-13 * (std::abs(du) + std::abs(dv) + std::abs(l.ed));
  if (d > bound) return false;
  if (d < -bound) return true;
  tmp = l.a * x.U;
  mpz_addmul(tmp.get_mpz_t(), l.b.get_mpz_t(), x.V.get_mpz_t());
  mpz_addmul(tmp.get_mpz_t(), l.e.get_mpz_t(), x.W.get_mpz_t());
  return sgn(tmp) <= 0;
}

void cross_lines(const Line& l1, const Line& l2, Vertex& x) {
  x.U = l1.b * l2.e - l1.e * l2.b;
  x.V = l1.e * l2.a - l1.a * l2.e;
  x.W = l1.a * l2.b - l1.b * l2.a;
  if (sgn(x.W) < 0) {
    x.U = -x.U, x.V = -x.V, x.W = -x.W;
  }
  x.u = ratio(x.U, x.W);
  x.v = ratio(x.V, x.W);
}

void set_square(FaceWorkspace& f) {
  // Lines 0..3: v >= -1, u <= 1, v <= 1, u >= -1 (counter-clockwise edges).
  const int coeff[4][3] = {{0, -1, -1}, {1, 0, -1}, {0, 1, -1}, {-1, 0, -1}};
  for (int i = 0; i < 4; ++i) {
    f.lines[i].a = coeff[i][0], f.lines[i].b = coeff[i][1], f.lines[i].e = coeff[i][2];
    finish_line(f.lines[i]);
  }
  f.line_count = 4;
  const int corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int i = 0; i < 4; ++i) {
    f.poly[i].U = corner[i][0], f.poly[i].V = corner[i][1], f.poly[i].W = 1;
    f.poly[i].u = corner[i][0], f.poly[i].v = corner[i][1];
    f.poly[i].out = i;
  }
  f.n = 4;
}

// Clips the polygon by line index `li` (Sutherland-Hodgman on symbolic vertices).
void clip(FaceWorkspace& f, int li) {
  const Line& l = f.lines[li];
  int m = 0;
  bool prev_in = inside(f.poly[f.n - 1], l, f.tmp);
  for (int i = 0; i < f.n; ++i) {
    const Vertex& prev = f.poly[(i + f.n - 1) % f.n];
    const Vertex& cur = f.poly[i];
    const bool cur_in = inside(cur, l, f.tmp);
    if (prev_in != cur_in) {
      Vertex& x = f.next[m++];
      cross_lines(f.lines[prev.out], l, x);
      x.out = cur_in ? prev.out : li;
    }
    if (cur_in) f.next[m++] = cur;
    prev_in = cur_in;
  }
  std::swap(f.poly, f.next);
  f.n = m;
}

// ---------------------------------------------------------------------------------------
// The volume sum: MPFR with an error bound, or exact rationals.

struct VolumeSum {
  bool exact_mode = false;
  mpz_class unclipped;  // sum of w_f * 4 over faces that need no clipping
  mpq_class exact;      // exact mode: sum of w_f * area_f over clipped faces
  mpfr_t approx, magnitude, x0, y0, x1, y1, t0, t1, t2, area2, area_mag, first_x, first_y;

  VolumeSum() {
    for (mpfr_ptr p : {approx, x0, y0, x1, y1, t0, t1, t2, area2, first_x, first_y}) {
      mpfr_init2(p, kPrecision);
    }
    mpfr_init2(magnitude, 64);
    mpfr_init2(area_mag, 64);
    reset(false);
  }
  ~VolumeSum() {
    for (mpfr_ptr p : {approx, magnitude, x0, y0, x1, y1, t0, t1, t2, area2, area_mag, first_x,
                       first_y}) {
      mpfr_clear(p);
    }
  }
  VolumeSum(const VolumeSum&) = delete;
  VolumeSum& operator=(const VolumeSum&) = delete;

  void reset(bool use_exact) {
    exact_mode = use_exact;
    unclipped = 0;
    exact = 0;
    mpfr_set_zero(approx, 1);
    mpfr_set_zero(magnitude, 1);
  }

  // Adds w * area(polygon), area = (1/2) sum_i (x_i y_{i+1} - x_{i+1} y_i).
  void add_polygon(const mpz_class& w, const FaceWorkspace& f) {
    if (f.n < 3) return;
    if (exact_mode) {
      mpq_class twice_area = 0;
      for (int i = 0; i < f.n; ++i) {
        const Vertex& p = f.poly[i];
        const Vertex& q = f.poly[(i + 1) % f.n];
        twice_area += mpq_class(p.U * q.V - q.U * p.V, p.W * q.W);
      }
      exact += mpq_class(w) * twice_area / 2;
      return;
    }
    mpfr_set_zero(area2, 1);
    mpfr_set_zero(area_mag, 1);
    // x_i, y_i for the first vertex; then walk the polygon.
    mpfr_set_z(x0, f.poly[0].U.get_mpz_t(), MPFR_RNDN);
    mpfr_div_z(x0, x0, f.poly[0].W.get_mpz_t(), MPFR_RNDN);
    mpfr_set_z(y0, f.poly[0].V.get_mpz_t(), MPFR_RNDN);
    mpfr_div_z(y0, y0, f.poly[0].W.get_mpz_t(), MPFR_RNDN);
    mpfr_set(first_x, x0, MPFR_RNDN);
    mpfr_set(first_y, y0, MPFR_RNDN);
    for (int i = 0; i < f.n; ++i) {
      if (i + 1 < f.n) {
        const Vertex& q = f.poly[i + 1];
        mpfr_set_z(x1, q.U.get_mpz_t(), MPFR_RNDN);
        mpfr_div_z(x1, x1, q.W.get_mpz_t(), MPFR_RNDN);
        mpfr_set_z(y1, q.V.get_mpz_t(), MPFR_RNDN);
        mpfr_div_z(y1, y1, q.W.get_mpz_t(), MPFR_RNDN);
      } else {
        mpfr_set(x1, first_x, MPFR_RNDN);
        mpfr_set(y1, first_y, MPFR_RNDN);
      }
      mpfr_mul(t0, x0, y1, MPFR_RNDN);
      mpfr_mul(t1, x1, y0, MPFR_RNDN);
      mpfr_abs(t2, t0, MPFR_RNDN);  // magnitude bound: |x0 y1| + |x1 y0|
      mpfr_add(area_mag, area_mag, t2, MPFR_RNDU);
      mpfr_abs(t2, t1, MPFR_RNDN);
      mpfr_add(area_mag, area_mag, t2, MPFR_RNDU);
      mpfr_sub(t0, t0, t1, MPFR_RNDN);
      mpfr_add(area2, area2, t0, MPFR_RNDN);
      mpfr_swap(x0, x1);
      mpfr_swap(y0, y1);
    }
    // approx += w * area2 / 2; magnitude += |w| * area_mag / 2.
    mpfr_mul_z(t0, area2, w.get_mpz_t(), MPFR_RNDN);
    mpfr_div_2ui(t0, t0, 1, MPFR_RNDN);
    mpfr_add(approx, approx, t0, MPFR_RNDN);
    mpfr_mul_z(t1, area_mag, w.get_mpz_t(), MPFR_RNDU);
    mpfr_abs(t1, t1, MPFR_RNDU);
    mpfr_div_2ui(t1, t1, 1, MPFR_RNDU);
    mpfr_add(magnitude, magnitude, t1, MPFR_RNDU);
  }
};

// ---------------------------------------------------------------------------------------

struct ExactWorkspace {
  IntegerBox a, b;
  mpz_class offset_b[3];     // B's centre in the frame (A's centre is the origin)
  mpz_class dot_ba[3][3];    // N^B_g . m^A_k
  mpz_class dot_ab[3][3];    // N^A_g . m^B_k
  mpz_class centre_b[3];     // N^B_g . (c_A - c_B)
  mpz_class centre_a[3];     // N^A_g . (c_B - c_A)
  mpz_class q, reach, hi, lo, w;
  FaceWorkspace face;
  VolumeSum sum;
  long min_exponent = 0;
};

// Clips face (k, s) of box X by the slabs of box Y and adds its term to the sum.
// dot[g][k] = N^Y_g . m^X_k, centre[g] = N^Y_g . (c_X - c_Y).
// A B face lying in an A face's plane with the same outward normal is skipped: the A face
// already counts that region.
void add_face(ExactWorkspace& ws, const IntegerBox& y, const mpz_class (&dot)[3][3],
              const mpz_class (&centre)[3], int k, int s, const mpz_class& weight,
              bool face_of_b, const IntegerBox& x) {
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  FaceWorkspace& f = ws.face;
  bool clip_upper[3] = {}, clip_lower[3] = {};
  bool any = false;
  for (int g = 0; g < 3; ++g) {
    const mpz_class& a = dot[g][i];
    const mpz_class& b = dot[g][j];
    if (s > 0) ws.q = centre[g] + dot[g][k];
    else ws.q = centre[g] - dot[g][k];
    if (sgn(a) == 0 && sgn(b) == 0 && (ws.q == y.det || ws.q == -y.det)) {
      // The face lies in one of Y's planes. For a B face in an A plane with the same
      // outward normal the A face already counts the shared region: skip this one.
      if (face_of_b) {
        mpz_class normal_dot = 0;  // N^B_k . N^A_g
        for (int axis = 0; axis < 3; ++axis) normal_dot += x.normal[k][axis] * y.normal[g][axis];
        const bool same = (sgn(normal_dot) * s > 0) == (sgn(ws.q) > 0);
        if (same) return;
      }
      continue;  // the slab imposes nothing on this face
    }
    ws.reach = abs(a) + abs(b);
    ws.hi = ws.q + ws.reach;  // a*u + b*v + q ranges over [q - reach, q + reach]
    ws.lo = ws.q - ws.reach;
    if (ws.lo > y.det || ws.hi < -y.det) return;  // face entirely outside Y
    clip_upper[g] = ws.hi > y.det;
    clip_lower[g] = ws.lo < -y.det;
    any = any || clip_upper[g] || clip_lower[g];
    if (clip_upper[g] || clip_lower[g]) {
      // Store q for this slab in the line slots filled below.
      Line& upper = f.lines[4 + 2 * g];
      upper.a = a, upper.b = b, upper.e = ws.q - y.det;
      Line& lower = f.lines[5 + 2 * g];
      lower.a = -a, lower.b = -b, lower.e = -ws.q - y.det;
    }
  }
  if (!any) {
    mpz_addmul_ui(ws.sum.unclipped.get_mpz_t(), weight.get_mpz_t(), 4);
    return;
  }
  set_square(f);
  for (int g = 0; g < 3; ++g) {
    if (clip_upper[g]) {
      finish_line(f.lines[4 + 2 * g]);
      clip(f, 4 + 2 * g);
      if (f.n == 0) return;
    }
    if (clip_lower[g]) {
      finish_line(f.lines[5 + 2 * g]);
      clip(f, 5 + 2 * g);
      if (f.n == 0) return;
    }
  }
  ws.sum.add_polygon(weight, f);
}

void accumulate_faces(ExactWorkspace& ws) {
  // Faces of A (centre at the origin): weight det_A.
  for (int k = 0; k < 3; ++k) {
    for (const int s : {-1, 1}) {
      add_face(ws, ws.b, ws.dot_ba, ws.centre_b, k, s, ws.a.det, false, ws.a);
    }
  }
  // Faces of B: weight det_B + s * (c_B . N^B_k).
  for (int k = 0; k < 3; ++k) {
    mpz_class c_dot_n = 0;
    for (int axis = 0; axis < 3; ++axis) c_dot_n += ws.offset_b[axis] * ws.b.normal[k][axis];
    for (const int s : {-1, 1}) {
      if (s > 0) ws.w = ws.b.det + c_dot_n;
      else ws.w = ws.b.det - c_dot_n;
      add_face(ws, ws.a, ws.dot_ab, ws.centre_a, k, s, ws.w, true, ws.b);
    }
  }
}

void set_up(const OrientedBox& a, const OrientedBox& b, ExactWorkspace& ws) {
  Dyadic ma[3][3], mb[3][3], ca[3], cb[3];
  long emin = LONG_MAX;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      ma[r][k] = product_half(a.rotation(r, k), a.size[k]);
      mb[r][k] = product_half(b.rotation(r, k), b.size[k]);
      emin = std::min({emin, ma[r][k].exponent, mb[r][k].exponent});
    }
    ca[r] = to_dyadic(a.center[r]);
    cb[r] = to_dyadic(b.center[r]);
    emin = std::min({emin, ca[r].exponent, cb[r].exponent});
  }
  ws.min_exponent = emin;
  mpz_class centre_a[3];
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      scale_to_integer(ma[r][k], emin, ws.a.m[r][k]);
      scale_to_integer(mb[r][k], emin, ws.b.m[r][k]);
    }
    scale_to_integer(ca[r], emin, centre_a[r]);
    scale_to_integer(cb[r], emin, ws.offset_b[r]);
    ws.offset_b[r] -= centre_a[r];
    ws.a.c[r] = 0;
    ws.b.c[r] = ws.offset_b[r];
  }
  finish_box(ws.a);
  finish_box(ws.b);
  for (int g = 0; g < 3; ++g) {
    ws.centre_b[g] = 0;
    ws.centre_a[g] = 0;
    for (int axis = 0; axis < 3; ++axis) {
      ws.centre_b[g] -= ws.b.normal[g][axis] * ws.offset_b[axis];
      ws.centre_a[g] += ws.a.normal[g][axis] * ws.offset_b[axis];
    }
    for (int k = 0; k < 3; ++k) {
      ws.dot_ba[g][k] = 0;
      ws.dot_ab[g][k] = 0;
      for (int axis = 0; axis < 3; ++axis) {
        ws.dot_ba[g][k] += ws.b.normal[g][axis] * ws.a.m[axis][k];
        ws.dot_ab[g][k] += ws.a.normal[g][axis] * ws.b.m[axis][k];
      }
    }
  }
}

// Rounds x*(1 -+ rel) to double; returns true and the double if both agree.
bool certified_round(mpfr_srcptr x, mpfr_srcptr rel, double& out) {
  mpfr_t lo, hi, one;
  mpfr_init2(lo, kPrecision);
  mpfr_init2(hi, kPrecision);
  mpfr_init2(one, kPrecision);
  mpfr_set_ui(one, 1, MPFR_RNDN);
  mpfr_sub(lo, one, rel, MPFR_RNDD);
  mpfr_add(hi, one, rel, MPFR_RNDU);
  mpfr_mul(lo, lo, x, MPFR_RNDD);
  mpfr_mul(hi, hi, x, MPFR_RNDU);
  const double dlo = mpfr_get_d(lo, MPFR_RNDN);
  const double dhi = mpfr_get_d(hi, MPFR_RNDN);
  mpfr_clear(lo);
  mpfr_clear(hi);
  mpfr_clear(one);
  out = dlo;
  return dlo == dhi;
}

// From the MPFR sum: true and the result if every value is certified.
bool result_from_approximation(ExactWorkspace& ws, IouResult& result) {
  VolumeSum& sum = ws.sum;
  mpfr_t t, err, rel, total, uni, value;
  for (mpfr_ptr p : {t, total, uni, value}) mpfr_init2(p, kPrecision);
  mpfr_init2(err, 64);
  mpfr_init2(rel, 64);
  // t = 3V = unclipped + approx; err = 2^-240 * (|unclipped| + magnitude).
  mpfr_set_z(t, sum.unclipped.get_mpz_t(), MPFR_RNDN);
  mpfr_add(t, t, sum.approx, MPFR_RNDN);
  mpfr_set_z(err, sum.unclipped.get_mpz_t(), MPFR_RNDU);
  mpfr_abs(err, err, MPFR_RNDU);
  mpfr_add(err, err, sum.magnitude, MPFR_RNDU);
  mpfr_mul_2si(err, err, kErrorExponent, MPFR_RNDU);
  bool ok = false;
  // Certify only well away from zero: |t| > 2^20 err.
  mpfr_mul_2si(value, err, 20, MPFR_RNDU);
  if (mpfr_cmpabs(t, value) > 0) {
    mpfr_div(rel, err, t, MPFR_RNDU);
    mpfr_abs(rel, rel, MPFR_RNDU);
    // union3 = 24 (det_A + det_B) - t; volumes in the world: /3 * 2^(3 Emin).
    mpz_class dets = ws.a.det + ws.b.det;
    mpfr_set_z(total, dets.get_mpz_t(), MPFR_RNDN);
    mpfr_mul_ui(total, total, 24, MPFR_RNDN);
    mpfr_sub(uni, total, t, MPFR_RNDN);
    // IoU = t / union3: relative error <= 2.1 rel + 2^-250.
    mpfr_div(value, t, uni, MPFR_RNDN);
    mpfr_t rel_iou;
    mpfr_init2(rel_iou, 64);
    mpfr_mul_d(rel_iou, rel, 2.1, MPFR_RNDU);
    mpfr_t tiny;
    mpfr_init2(tiny, 64);
    mpfr_set_ui_2exp(tiny, 1, -250, MPFR_RNDU);
    mpfr_add(rel_iou, rel_iou, tiny, MPFR_RNDU);
    ok = certified_round(value, rel_iou, result.iou);
    const long shift = 3 * ws.min_exponent;
    if (ok) {
      mpfr_div_ui(value, t, 3, MPFR_RNDN);
      mpfr_mul_2si(value, value, shift, MPFR_RNDN);
      mpfr_add(rel, rel, tiny, MPFR_RNDU);
      ok = certified_round(value, rel, result.intersection_volume);
    }
    if (ok) {
      mpfr_div_ui(value, uni, 3, MPFR_RNDN);
      mpfr_mul_2si(value, value, shift, MPFR_RNDN);
      ok = certified_round(value, rel, result.union_volume);
    }
    mpfr_clear(rel_iou);
    mpfr_clear(tiny);
  }
  for (mpfr_ptr p : {t, err, rel, total, uni, value}) mpfr_clear(p);
  return ok;
}

IouResult result_from_exact(ExactWorkspace& ws) {
  const mpq_class t = mpq_class(ws.sum.unclipped) + ws.sum.exact;  // 3V
  const mpq_class union3 = mpq_class(24 * (ws.a.det + ws.b.det)) - t;
  mpq_class scale = 1;  // 2^(3 Emin) / 3
  const long shift = 3 * ws.min_exponent;
  if (shift >= 0) mpq_mul_2exp(scale.get_mpq_t(), scale.get_mpq_t(), static_cast<mp_bitcnt_t>(shift));
  else mpq_div_2exp(scale.get_mpq_t(), scale.get_mpq_t(), static_cast<mp_bitcnt_t>(-shift));
  scale /= 3;
  IouResult result;
  result.iou = internal::round_to_nearest(t / union3);
  result.intersection_volume = internal::round_to_nearest(t * scale);
  result.union_volume = internal::round_to_nearest(union3 * scale);
  return result;
}

}  // namespace

IouResult box_iou_exact(const OrientedBox& a, const OrientedBox& b) {
  thread_local ExactWorkspace ws;
  set_up(a, b, ws);
  ws.sum.reset(false);
  accumulate_faces(ws);
  IouResult result;
  if (result_from_approximation(ws, result)) return result;
  ws.sum.reset(true);
  accumulate_faces(ws);
  return result_from_exact(ws);
}

}  // namespace aos::geometry
