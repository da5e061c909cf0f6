#pragma once
// Intersection over union of two oriented boxes (docs/geometry.md, "3D IoU").
//
// Both methods map box A affinely onto the cube [-1,1]^3 (IoU is invariant under affine
// maps) and sum, by the divergence theorem, height * area over the faces of the
// intersection's boundary: the parts of A's faces inside B and of B's faces inside A, a
// face shared by both boxes with the same outward normal counted once.
//  - box_iou_exact: each face square clipped by the other box's three slabs, on exact
//    integers; the box is the exact parallelepiped center + R * diag(size/2) * [-1,1]^3
//    of the stored doubles, and every returned value is the exact value rounded once to
//    the nearest double.
//  - box_iou_fast: double precision for hot paths. Yaw-only pairs: footprint clip times
//    height overlap. Otherwise each face polygon is the other box's cross-section by the
//    face plane clipped to the face square, heights taken from a corner of A (three faces
//    drop out); a 1e-12 relative coplanarity tolerance; in the smaller box's frame; pairs
//    with faces within ~1e-6 of coplanar but not shared go to the exact method. Agrees
//    with exact to 1e-9 and always returns an IoU in [0, 1] (docs/reliability.md).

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
