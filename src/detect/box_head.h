#pragma once
// The 3D box head (docs/detector.md, "Box head"), the role of Frustum PointNets' T-Net and
// box estimator: a geometric frame from the region's points, then fitted per-category
// residuals.
//
// Frame: the minimum-area rectangle of the points' footprint (x, z) gives a centre, two
// axes and visible extents; axis u is the rectangle axis closer to the viewing direction,
// pointing away from the camera, w is u turned by +90 deg; y_min / y_max bound the points.
// Outputs (each divided by its scale, kBoxOutputScale): the centre offset along u (positive
// = away from the camera: the unseen back half of a half-seen object), along w and in y from
// the points' mid-height, log sizes along u, w, y relative to the category's mean, and the
// heading residual in (-45, 45] deg that turns u onto the box's nearer axis. A footprint
// rectangle is symmetric under 180 deg and (with the sizes swapped) 90 deg turns, so the
// heading is only ever needed modulo 90 deg.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/oriented_box.h"
#include "src/detect/region_features.h"

namespace aos::detect {

struct RegionFrame {
  Eigen::Vector2d center_xz = Eigen::Vector2d::Zero();
  Eigen::Vector2d axis_u = Eigen::Vector2d::UnitX(), axis_w = Eigen::Vector2d::UnitY();
  double extent_u = 0, extent_w = 0;  ///< Visible footprint extents, metres.
  double y_min = 0, y_max = 0;
  double range_m = 0;                 ///< Horizontal camera distance to the centre.
  double elevation = 0;               ///< Angle of the centre below the camera, radians.
};

/// The frame of `points_W` (at least one) seen from `camera_W`. With `base_trim` > 0
/// (DetectorModel::frame_base_trim), a region more than 5 cm tall takes its footprint from
/// the points above its lowest one by more than that share of its height (when at least
/// three are): a small object's segment often holds a strip of the table top or shelf it
/// stands on, at its base's height, which would widen and shift the footprint. y_min and
/// y_max are always of every point.
RegionFrame region_frame(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3f& camera_W,
                         double base_trim = 0.0);

/// The frame of proposal k of `gen`'s frame, from at most ~2,000 of its pixels' points
/// (every n-th pixel). Fitting and inference both use it, so their frames agree exactly;
/// `pixels` and `points` are scratch buffers, reused.
RegionFrame proposal_frame(const ProposalGenerator& gen, int k, std::vector<int>& pixels,
                           std::vector<Eigen::Vector3f>& points, double base_trim = 0.0);

inline constexpr int kBoxInputCount = 12;
inline constexpr int kBoxOutputCount = 7;
inline constexpr double kBoxOutputScale = 0.1;  ///< metres, log units and radians alike

using BoxInputs = Eigen::Matrix<float, kBoxInputCount, 1>;
using BoxOutputs = Eigen::Matrix<float, kBoxOutputCount, 1>;

/// Inputs of the per-category linear box head: 1, extents (u, w, height), y_min, y_max,
/// range, elevation, and the region's border, behind and rests fractions and up share.
BoxInputs box_inputs(const RegionFrame& frame, const RegionFeatures& features);

/// Box input version 2 (DetectorModel::box_input_version): three more inputs, the logs of
/// the visible extents along u and w and of the height. The heads predict log sizes, and a
/// category whose sizes span a factor of three (statues: 11-41 cm wide) is closer to
/// linear in the logs of what is seen than in the extents themselves.
inline constexpr int kBoxLogInputCount = 3;
using BoxLogInputs = Eigen::Matrix<float, kBoxLogInputCount, 1>;
BoxLogInputs box_log_inputs(const RegionFrame& frame);

/// The regression targets for a true box (yaw about +y), given the category's mean log
/// size (u/w order is that of the box's footprint axes matched to u and w).
BoxOutputs box_targets(const RegionFrame& frame, const geometry::OrientedBox& truth,
                       const Eigen::Vector3f& mean_log_size);

/// The predicted box for head outputs.
geometry::OrientedBox box_from_outputs(const RegionFrame& frame, const BoxOutputs& outputs,
                                       const Eigen::Vector3f& mean_log_size);

/// The box of the frame itself (visible extents, no residuals): the untrained baseline.
geometry::OrientedBox frame_box(const RegionFrame& frame);

}  // namespace aos::detect
