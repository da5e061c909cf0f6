#pragma once
// Intersection over union of two oriented boxes (docs/geometry.md, "3D IoU").
//
// Both methods use one algorithm: map box A affinely onto the cube [-1,1]^3 (IoU is
// invariant under affine maps), then sum the divergence-theorem contributions of the 12
// faces of the intersection's boundary: each face of A clipped by B's three slabs and each
// face of B clipped by A's, a face shared by both boxes with the same outward normal
// counted once. Each clip is a square clipped by six half-planes in the face's own 2D
// coordinates.
//  - box_iou_exact: GMP rationals on the double inputs; the box is the exact
//    parallelepiped center + R * diag(size/2) * [-1,1]^3 of the stored doubles, and every
//    returned value is the exact value rounded once to the nearest double.
//  - box_iou_fast: the same algorithm in double with a 1e-12 coplanarity tolerance, for
//    hot paths; agrees with exact to 1e-9 and always returns an IoU in [0, 1].

#include "geometry/oriented_box.h"

namespace aos::geometry {

struct IouResult {
  double iou = 0.0;                  ///< In [0, 1].
  double intersection_volume = 0.0;  ///< Cubic metres.
  double union_volume = 0.0;         ///< Cubic metres.
};

enum class IouMethod { kExact, kFast };

/// Exact IoU. Inputs are trusted to be valid boxes (see validate_box).
IouResult box_iou_exact(const OrientedBox& a, const OrientedBox& b);

/// Double-precision IoU; no allocation.
IouResult box_iou_fast(const OrientedBox& a, const OrientedBox& b);

inline IouResult box_iou(const OrientedBox& a, const OrientedBox& b, IouMethod method) {
  return method == IouMethod::kExact ? box_iou_exact(a, b) : box_iou_fast(a, b);
}

}  // namespace aos::geometry
