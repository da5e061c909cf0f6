#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "geometry/box_iou.h"
#include "geometry/internal/box_iou_core.h"

namespace aos::geometry {

namespace {

// Relative tolerance under which a B face counts as lying in an A face's plane. Without
// one, identical rotated boxes lose faces to rounding (IoU 0.5 instead of 1).
constexpr double kCoplanarTolerance = 1e-12;

struct DoubleTolerance {
  static bool negligible_against(double x, double y, double reference) {
    const double scale = std::max({std::abs(x), std::abs(y), std::abs(reference)});
    return std::abs(x) + std::abs(y) <= kCoplanarTolerance * scale;
  }
  static bool equal(double x, double y) {
    return std::abs(x - y) <= kCoplanarTolerance * (std::abs(x) + std::abs(y));
  }
};

}  // namespace

IouResult box_iou_fast(const OrientedBox& a, const OrientedBox& b) {
  // Normalised frame of A: x = M_A^{-1} (p_W - c_A) maps A onto [-1,1]^3.
  const Eigen::Matrix3d ma_inv =
      (0.5 * a.size).cwiseInverse().asDiagonal() * a.rotation.inverse();
  const Eigen::Matrix3d m_eigen = ma_inv * b.rotation * (0.5 * b.size).asDiagonal();
  const Eigen::Vector3d c_eigen = ma_inv * (b.center - a.center);
  double m[3][3];
  double c[3];
  for (int r = 0; r < 3; ++r) {
    c[r] = c_eigen[r];
    for (int k = 0; k < 3; ++k) m[r][k] = m_eigen(r, k);
  }
  internal::IouScratch<double> scratch;
  double det_abs = 0.0;
  internal::intersection_volume3<double, DoubleTolerance>(m, c, scratch, det_abs);

  // Normalised volumes: A is 8, the intersection volume3 / 3.
  const double volume_a = a.volume();
  const double volume_b = b.volume();
  const double fraction_of_a = std::clamp(scratch.volume3 / 24.0, 0.0, 1.0);
  const double intersection = std::min(fraction_of_a * volume_a, std::min(volume_a, volume_b));
  IouResult result;
  result.intersection_volume = intersection;
  result.union_volume = volume_a + volume_b - intersection;
  result.iou = result.union_volume > 0.0
                   ? std::clamp(intersection / result.union_volume, 0.0, 1.0)
                   : 0.0;
  return result;
}

}  // namespace aos::geometry
