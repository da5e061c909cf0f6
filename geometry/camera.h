#pragma once
// Pinhole camera model and the agent's camera pose (docs/geometry.md, "Camera").
//
// Camera frame C follows OpenCV: +x right, +y down, +z forward (the optical axis). An agent
// at yaw 0 looks along world +z; yaw turns that towards +x (the rotation R_y(yaw) of
// oriented_box.h). Horizon is the camera pitch as in AI2-THOR: positive looks down.

#include <Eigen/Geometry>

namespace aos::geometry {

struct PinholeCamera {
  int width = 300;         ///< Pixels.
  int height = 300;        ///< Pixels.
  double hfov_deg = 90.0;  ///< Horizontal field of view, degrees, in (0, 180).

  /// Focal length in pixels (square pixels: fx = fy).
  double focal_px() const;
  /// tan of half the horizontal / vertical field of view.
  double tan_half_hfov() const;
  double tan_half_vfov() const;
  /// True if p_C (camera frame) lies strictly in front of the camera and inside the
  /// image's field of view (borders included).
  bool in_view(const Eigen::Vector3d& p_C) const;
};

/// X_WC, the camera's pose in the world, for a camera at `position_W` looking along
/// yaw (radians, about +y) pitched down by horizon (radians).
Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position_W, double yaw_rad,
                              double horizon_rad);

}  // namespace aos::geometry
