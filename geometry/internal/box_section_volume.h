#pragma once
// The double-precision general-rotation IoU kernel of box_iou_fast. Private to geometry/.
//
// Same divergence-theorem sum as box_iou_core.h (3 vol(A ∩ B) = sum of height * area over
// the intersection's boundary faces), but each face polygon is built the other way round:
// instead of clipping a face square by the other box's three slabs (six dot-product
// half-planes), the other box is cut by the face's plane (its 8 vertices in this frame are
// compared with the plane coordinate; kSectionTable gives the crossed edges in order) and
// the cross-section, at most a hexagon, is clipped to the face square by axis-aligned
// compares. Both boxes' vertices are computed once, each in the other's normalised frame.
// The heights are taken from a corner of A on the cut side of each axis, so A's three
// faces through it drop out and at most three of A's faces and six of B's are clipped.
// Shared faces are decided once with DoubleTolerance, as in the slab kernel.

#include "geometry/oriented_box.h"

namespace aos::geometry::internal {

/// B in the normalised frame of A: x = M_A^{-1} (p_W - c_A) maps A onto [-1,1]^3 and B
/// onto {c + M u : u in [-1,1]^3}, M = M_A^{-1} R_B diag(size_B / 2).
void normalised_frame(const OrientedBox& a, const OrientedBox& b, double (&m)[3][3],
                      double (&c)[3]);

enum class SectionStatus {
  kDone,          ///< volume3 is set.
  kInvalidSplit,  ///< Rounding on a near-coplanar face gave a vertex split no plane makes.
  kNearCoplanar,  ///< A face plane cuts an edge of the other box whose two ends both lie
                  ///< within kNearCoplanarBand of it: the crossing point is ill-conditioned
                  ///< and the two boxes' face terms no longer cancel to 1e-9.
};

/// Ends of a cut edge closer than this to the cutting plane (in the normalised frame,
/// where the planes are at +-1) make the cross-section ill-conditioned.
inline constexpr double kNearCoplanarBand = 1e-6;

/// Input: B = {c + M u : u in [-1,1]^3} in the normalised frame of A = [-1,1]^3, M
/// invertible (m[row][col]). On kDone sets volume3 = 3 vol(A ∩ B) in that frame; otherwise
/// leaves it unset and the caller uses another kernel.
SectionStatus section_volume3(const double (&m)[3][3], const double (&c)[3], double& volume3);

}  // namespace aos::geometry::internal
