// Reference exact IoU: the shared core (box_iou_core.h) run on GMP rationals (mpq_class,
// the type behind CGAL::Exact_rational) in A's normalised frame. Simple and slow
// (~1 ms a pair: every operation normalises a growing fraction); the tests hold
// box_iou_exact to it bit for bit.
#include <gmpxx.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "geometry/box_iou.h"
#include "geometry/internal/box_iou_core.h"
#include "geometry/internal/exact_rounding.h"

namespace aos::geometry {

namespace {

struct ExactTolerance {
  static bool negligible_against(const mpq_class& x, const mpq_class& y, const mpq_class&) {
    return sgn(x) == 0 && sgn(y) == 0;
  }
  static bool equal(const mpq_class& x, const mpq_class& y) { return x == y; }
  static bool beyond(const mpq_class& x, const mpq_class& y) { return x > y; }
};

// M = R diag(size / 2), exact.
void half_extent_matrix(const OrientedBox& box, mpq_class (&m)[3][3]) {
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      m[r][k] = mpq_class(box.rotation(r, k)) * mpq_class(box.size[k]);
      m[r][k] /= 2;
    }
  }
}

}  // namespace

namespace internal {

IouResult box_iou_exact_reference(const OrientedBox& a, const OrientedBox& b) {
  mpq_class ma[3][3], mb[3][3];
  half_extent_matrix(a, ma);
  half_extent_matrix(b, mb);
  // adj(M_A) (transposed cofactors) and det(M_A): M_A^{-1} = adj / det.
  mpq_class adj[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      const int r1 = (k + 1) % 3, r2 = (k + 2) % 3;  // adj[r][k] = cofactor(k, r)
      const int c1 = (r + 1) % 3, c2 = (r + 2) % 3;
      adj[r][k] = ma[r1][c1] * ma[r2][c2] - ma[r1][c2] * ma[r2][c1];
    }
  }
  const mpq_class det_a = ma[0][0] * adj[0][0] + ma[0][1] * adj[1][0] + ma[0][2] * adj[2][0];
  mpq_class m[3][3], c[3];
  mpq_class offset[3];
  for (int i = 0; i < 3; ++i) offset[i] = mpq_class(b.center[i]) - mpq_class(a.center[i]);
  for (int r = 0; r < 3; ++r) {
    c[r] = (adj[r][0] * offset[0] + adj[r][1] * offset[1] + adj[r][2] * offset[2]) / det_a;
    for (int k = 0; k < 3; ++k) {
      m[r][k] = (adj[r][0] * mb[0][k] + adj[r][1] * mb[1][k] + adj[r][2] * mb[2][k]) / det_a;
    }
  }
  internal::IouScratch<mpq_class> scratch;
  mpq_class det_m;
  internal::intersection_volume3<mpq_class, ExactTolerance>(m, c, scratch, det_m);

  // World volumes: vol(A) = 8 |det M_A|, vol(B) = vol(A) |det M|, intersection
  // = vol(A) * volume3 / 24.
  const mpq_class volume_a = 8 * abs(det_a);
  const mpq_class volume_b = volume_a * det_m;
  const mpq_class intersection = volume_a * scratch.volume3 / 24;
  const mpq_class union_volume = volume_a + volume_b - intersection;
  IouResult result;
  result.intersection_volume = internal::round_to_nearest(intersection);
  result.union_volume = internal::round_to_nearest(union_volume);
  result.iou = internal::round_to_nearest(intersection / union_volume);
  return result;
}

}  // namespace internal
}  // namespace aos::geometry
