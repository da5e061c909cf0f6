#pragma once
// Correct rounding of GMP rationals and the reference exact IoU (private to geometry/).

#include <gmpxx.h>

#include "geometry/box_iou.h"

namespace aos::geometry::internal {

/// The double nearest to q, ties to even (mpq_get_d truncates toward zero).
double round_to_nearest(const mpq_class& q);

/// The shared core on mpq_class in A's normalised frame: slow, simple, exact. The tests
/// hold box_iou_exact to it bit for bit.
IouResult box_iou_exact_reference(const OrientedBox& a, const OrientedBox& b);

}  // namespace aos::geometry::internal
