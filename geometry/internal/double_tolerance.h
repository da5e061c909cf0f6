#pragma once
// The comparisons box_iou_core.h and box_section_volume.h take in double precision.
// Private to geometry/.

#include <algorithm>
#include <cmath>

namespace aos::geometry::internal {

// Relative tolerance under which a B face counts as lying in an A face's plane. Without
// one, identical rotated boxes lose faces to rounding (IoU 0.5 instead of 1).
inline constexpr double kCoplanarTolerance = 1e-12;

struct DoubleTolerance {
  static bool negligible_against(double x, double y, double reference) {
    const double scale = std::max({std::abs(x), std::abs(y), std::abs(reference)});
    return std::abs(x) + std::abs(y) <= kCoplanarTolerance * scale;
  }
  static bool equal(double x, double y) {
    return std::abs(x - y) <= kCoplanarTolerance * (std::abs(x) + std::abs(y));
  }
  static bool beyond(double x, double y) {
    return x - y > kCoplanarTolerance * (std::abs(x) + std::abs(y));
  }
};

}  // namespace aos::geometry::internal
