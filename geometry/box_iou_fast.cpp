#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "geometry/box_iou.h"
#include "geometry/internal/box_iou_core.h"
#include "geometry/internal/box_section_volume.h"
#include "geometry/internal/double_tolerance.h"

namespace aos::geometry {

namespace {

bool is_yaw_only(const Eigen::Matrix3d& r) {
  return r(1, 1) == 1.0 && r(0, 1) == 0.0 && r(2, 1) == 0.0 && r(1, 0) == 0.0 && r(1, 2) == 0.0;
}

// Keeps the part of a 2D polygon with coordinate `axis` <= bound (sign = +1) or
// >= -bound (sign = -1).
int clip_axis(const double (&in)[10][2], int n, int axis, double sign, double bound,
              double (&out)[10][2]) {
  int m = 0;
  const double* prev = in[n - 1];
  double prev_d = sign * prev[axis] - bound;
  for (int i = 0; i < n; ++i) {
    const double* cur = in[i];
    const double cur_d = sign * cur[axis] - bound;
    if ((prev_d <= 0.0) != (cur_d <= 0.0)) {
      const double t = prev_d / (prev_d - cur_d);
      out[m][0] = prev[0] + t * (cur[0] - prev[0]);
      out[m][1] = prev[1] + t * (cur[1] - prev[1]);
      ++m;
    }
    if (cur_d <= 0.0) {
      out[m][0] = cur[0];
      out[m][1] = cur[1];
      ++m;
    }
    prev = cur;
    prev_d = cur_d;
  }
  return m;
}

// Both boxes rotate about +y only: the intersection is a footprint polygon (B's rectangle
// clipped by A's, in A's frame) times the overlap of the vertical extents.
double yaw_intersection_volume(const OrientedBox& a, const OrientedBox& b) {
  const double y_overlap = std::min(a.center.y() + 0.5 * a.size.y(), b.center.y() + 0.5 * b.size.y()) -
                           std::max(a.center.y() - 0.5 * a.size.y(), b.center.y() - 0.5 * b.size.y());
  if (y_overlap <= 0.0) return 0.0;
  // 2D coordinates (x, z) in A's frame: p_A = R_A^T (p_W - c_A).
  const Eigen::Matrix3d r = a.rotation.transpose() * b.rotation;
  const Eigen::Vector3d c = a.rotation.transpose() * (b.center - a.center);
  const double ex[2] = {0.5 * b.size.x() * r(0, 0), 0.5 * b.size.x() * r(2, 0)};
  const double ez[2] = {0.5 * b.size.z() * r(0, 2), 0.5 * b.size.z() * r(2, 2)};
  double poly[10][2], scratch[10][2];
  const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k) {
    poly[k][0] = c.x() + su[k] * ex[0] + sv[k] * ez[0];
    poly[k][1] = c.z() + su[k] * ex[1] + sv[k] * ez[1];
  }
  const double hx = 0.5 * a.size.x(), hz = 0.5 * a.size.z();
  int n = clip_axis(poly, 4, 0, 1.0, hx, scratch);
  if (n > 0) n = clip_axis(scratch, n, 0, -1.0, hx, poly);
  if (n > 0) n = clip_axis(poly, n, 1, 1.0, hz, scratch);
  if (n > 0) n = clip_axis(scratch, n, 1, -1.0, hz, poly);
  double twice_area = 0.0;
  for (int i = 0, j = n - 1; i < n; j = i++) {
    twice_area += poly[j][0] * poly[i][1] - poly[i][0] * poly[j][1];
  }
  return std::abs(0.5 * twice_area) * y_overlap;
}

double general_intersection_volume(const OrientedBox& a, const OrientedBox& b) {
  double m[3][3];
  double c[3];
  internal::normalised_frame(a, b, m, c);
  double volume3 = 0.0;
  switch (internal::section_volume3(m, c, volume3)) {
    case internal::SectionStatus::kDone: break;
    case internal::SectionStatus::kInvalidSplit: {
      // Rounding on a near-coplanar face gave a vertex split no plane makes: clip the
      // face squares by slabs instead, which needs no table.
      internal::IouScratch<double> scratch;
      double det_abs = 0.0;
      internal::intersection_volume3<double, internal::DoubleTolerance>(m, c, scratch, det_abs);
      volume3 = scratch.volume3;
      break;
    }
    case internal::SectionStatus::kNearCoplanar:
      // Faces within about 1e-6 of coplanar but not on each other (nearly identical
      // boxes): no double kernel keeps 1e-9 here, so this rare case is computed exactly.
      return box_iou_exact(a, b).intersection_volume;
  }
  // Normalised volumes: A is 8, the intersection volume3 / 3.
  return std::clamp(volume3 / 24.0, 0.0, 1.0) * a.volume();
}

}  // namespace

IouResult box_iou_fast(const OrientedBox& a, const OrientedBox& b) {
  const double volume_a = a.volume();
  const double volume_b = b.volume();
  // The general kernel works in the frame of its first box, where the other's vertices
  // carry the rounding; the smaller box's frame keeps that error small against the
  // intersection (it matters for sizes apart by many orders of magnitude).
  const double raw = is_yaw_only(a.rotation) && is_yaw_only(b.rotation) ? yaw_intersection_volume(a, b)
                     : volume_b < volume_a                                ? general_intersection_volume(b, a)
                                                                          : general_intersection_volume(a, b);
  const double intersection = std::clamp(raw, 0.0, std::min(volume_a, volume_b));
  IouResult result;
  result.intersection_volume = intersection;
  result.union_volume = volume_a + volume_b - intersection;
  result.iou = result.union_volume > 0.0
                   ? std::clamp(intersection / result.union_volume, 0.0, 1.0)
                   : 0.0;
  return result;
}

}  // namespace aos::geometry
