#pragma once
// Oriented 3D boxes. Frame convention (docs/geometry.md): world frame W is right-handed,
// +y up, metres. A box B is its centre p_WB, its full extents `size` along its own axes and
// the rotation R_WB, so that a point of the box p_W = R_WB * p_B + p_WB with p_B in
// [-size/2, size/2]. Yaw is a rotation about +y:
//   R_y(yaw) = [[cos, 0, sin], [0, 1, 0], [-sin, 0, cos]].

#include <array>
#include <string>

#include <Eigen/Core>

namespace aos::geometry {

struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< p_WB, metres.
  Eigen::Vector3d size = Eigen::Vector3d::Ones();    ///< Full extents, metres, each > 0.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R_WB, orthonormal, det +1.

  /// Volume in cubic metres (size.x * size.y * size.z).
  double volume() const { return size.prod(); }

  /// The 8 corners in pytorch3d's box3d_overlap order: corner k of the unit box is
  /// (0,0,0), (1,0,0), (1,1,0), (0,1,0), (0,0,1), (1,0,1), (1,1,1), (0,1,1), mapped by
  /// local = (unit - 0.5) * size, world = R * local + center.
  std::array<Eigen::Vector3d, 8> corners() const;
};

/// Largest |coordinate| and size accepted, metres: the volumes stay finite in double.
inline constexpr double kMaxBoxCoordinate = 1e9;

/// R_y(yaw) for a yaw in radians.
Eigen::Matrix3d yaw_rotation(double yaw_rad);

/// A box rotated by `yaw_rad` about +y.
/// @throws InputError if a value is not finite, a size is <= 0 or a centre coordinate or
///         size exceeds kMaxBoxCoordinate; the message names the field ("center.x",
///         "size.z", "yaw") and the value.
OrientedBox box_from_yaw(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                         double yaw_rad);

/// A box rotated by the Hamilton, active quaternion (w, x, y, z), normalised here.
/// @throws InputError as box_from_yaw, and if the quaternion is zero or not finite.
OrientedBox box_from_quaternion(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                                const Eigen::Vector4d& wxyz);

/// A box with an explicit rotation matrix, which must be orthonormal with det +1 to
/// within 1e-9 (max abs entry of R^T R - I).
/// @throws InputError as box_from_yaw, and "rotation is not orthonormal ..." otherwise.
OrientedBox box_from_rotation(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                              const Eigen::Matrix3d& rotation);

/// Tolerances of box_from_corners (see there): relative to the box diagonal, and relative
/// to the largest absolute corner coordinate (rounding of exported coordinates).
inline constexpr double kCornerShapeTolerance = 2e-3;
inline constexpr double kCornerCoordinateTolerance = 5e-3;

/// Recovers a box from 8 corners in the corners() order (either handedness is accepted:
/// a mirrored order describes the same point set). The centre is the corner mean, the
/// axes the averaged edge directions made orthonormal (polar decomposition). Every corner
/// must lie within max(2e-3 * box diagonal, 5e-3 * largest |corner coordinate|) of the
/// fitted box's corner: that admits float32 corners rounded to 4 significant digits (each
/// coordinate off by up to 5e-4 of its magnitude) and rejects a 1% skew of a box near the
/// origin.
/// @throws InputError "corners do not form a rectangular box: ..." or for non-finite
///         values, a degenerate (zero-size) box.
OrientedBox box_from_corners(const std::array<Eigen::Vector3d, 8>& corners);

/// Checks a box built by hand: finite values, sizes > 0, orthonormal rotation.
/// @throws InputError naming `name` + the field and value.
void validate_box(const OrientedBox& box, const std::string& name = "box");

}  // namespace aos::geometry
