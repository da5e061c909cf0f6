#include "geometry/oriented_box.h"

#include <cmath>

#include <Eigen/Dense>

#include "src/common/error.h"

namespace aos::geometry {

namespace {

constexpr double kOrthonormalTolerance = 1e-9;
constexpr std::array<int, 8> kCornerX = {0, 1, 1, 0, 0, 1, 1, 0};
constexpr std::array<int, 8> kCornerY = {0, 0, 1, 1, 0, 0, 1, 1};
constexpr std::array<int, 8> kCornerZ = {0, 0, 0, 0, 1, 1, 1, 1};

void require_finite(double value, const std::string& field) {
  if (!std::isfinite(value)) {
    throw InputError(field + " must be finite, got " + format_short(value));
  }
}

// Beyond this the volumes overflow in double (found by fuzz_box_pairs_csv: a corner at
// 2e160 m made an infinite size).
void require_within_limit(double value, const std::string& field) {
  if (!(std::abs(value) <= kMaxBoxCoordinate)) {
    throw InputError(field + " must be within +-" + format_short(kMaxBoxCoordinate) + " m, got " + format_short(value));
  }
}

void check_center_and_size(const Eigen::Vector3d& center, const Eigen::Vector3d& size) {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    require_finite(center[i], std::string("center.") + kAxis[i]);
    require_within_limit(center[i], std::string("center.") + kAxis[i]);
  }
  for (int i = 0; i < 3; ++i) {
    const std::string field = std::string("size.") + kAxis[i];
    require_finite(size[i], field);
    if (!(size[i] > 0.0)) {
      throw InputError(field + " must be > 0, got " + format_short(size[i]));
    }
    require_within_limit(size[i], field);
  }
}

void check_rotation(const Eigen::Matrix3d& rotation) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      require_finite(rotation(r, c),
                     "rotation(" + std::to_string(r) + "," + std::to_string(c) + ")");
    }
  }
  const double error =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (error > kOrthonormalTolerance) {
    throw InputError("rotation is not orthonormal: max |R^T R - I| = " +
                     format_short(error) + " > " + format_short(kOrthonormalTolerance));
  }
  if (rotation.determinant() < 0.0) {
    throw InputError("rotation is a reflection: det(R) = " +
                     format_short(rotation.determinant()));
  }
}

}  // namespace

std::array<Eigen::Vector3d, 8> OrientedBox::corners() const {
  std::array<Eigen::Vector3d, 8> result;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d unit(kCornerX[k], kCornerY[k], kCornerZ[k]);
    const Eigen::Vector3d local = (unit.array() - 0.5).matrix().cwiseProduct(size);
    result[k] = rotation * local + center;
  }
  return result;
}

Eigen::Matrix3d yaw_rotation(double yaw_rad) {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  Eigen::Matrix3d r;
  r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return r;
}

OrientedBox box_from_yaw(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                         double yaw_rad) {
  check_center_and_size(center, size);
  require_finite(yaw_rad, "yaw");
  return OrientedBox{center, size, yaw_rotation(yaw_rad)};
}

OrientedBox box_from_quaternion(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                                const Eigen::Vector4d& wxyz) {
  check_center_and_size(center, size);
  static const char* kName[4] = {"quaternion.w", "quaternion.x", "quaternion.y",
                                 "quaternion.z"};
  for (int i = 0; i < 4; ++i) require_finite(wxyz[i], kName[i]);
  const double norm = wxyz.norm();
  if (!(norm > 1e-12)) {
    throw InputError("quaternion must be non-zero, got (" + format_short(wxyz[0]) + ", " +
                     format_short(wxyz[1]) + ", " + format_short(wxyz[2]) + ", " +
                     format_short(wxyz[3]) + ")");
  }
  const Eigen::Quaterniond q(wxyz[0] / norm, wxyz[1] / norm, wxyz[2] / norm, wxyz[3] / norm);
  return OrientedBox{center, size, q.toRotationMatrix()};
}

OrientedBox box_from_rotation(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                              const Eigen::Matrix3d& rotation) {
  check_center_and_size(center, size);
  check_rotation(rotation);
  return OrientedBox{center, size, rotation};
}

OrientedBox box_from_corners(const std::array<Eigen::Vector3d, 8>& corners) {
  double largest_coordinate = 0.0;
  for (int k = 0; k < 8; ++k) {
    for (int i = 0; i < 3; ++i) {
      require_finite(corners[k][i], "corner " + std::to_string(k));
      require_within_limit(corners[k][i], "corner " + std::to_string(k));
      largest_coordinate = std::max(largest_coordinate, std::abs(corners[k][i]));
    }
  }
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const auto& c : corners) center += c;
  center /= 8.0;
  // Average each of the three edge directions over its four parallel edges.
  const auto& c = corners;
  const Eigen::Vector3d ex = ((c[1] - c[0]) + (c[2] - c[3]) + (c[5] - c[4]) + (c[6] - c[7])) / 4;
  const Eigen::Vector3d ey = ((c[3] - c[0]) + (c[2] - c[1]) + (c[7] - c[4]) + (c[6] - c[5])) / 4;
  const Eigen::Vector3d ez = ((c[4] - c[0]) + (c[5] - c[1]) + (c[6] - c[2]) + (c[7] - c[3])) / 4;
  const Eigen::Vector3d size(ex.norm(), ey.norm(), ez.norm());
  const double diagonal = size.norm();
  if (!(size.minCoeff() > 1e-12 * std::max(1.0, largest_coordinate))) {
    throw InputError("corners do not form a rectangular box: an edge has zero length");
  }
  Eigen::Matrix3d axes;
  axes.col(0) = ex / size.x();
  axes.col(1) = ey / size.y();
  axes.col(2) = ez / size.z();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(axes, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  // A mirrored corner order gives a reflection; flipping the z axis describes the same
  // point set with a proper rotation (corners() then lists it in right-handed order).
  const bool mirrored = rotation.determinant() < 0.0;
  if (mirrored) rotation.col(2) = -rotation.col(2);

  const double tolerance = std::max(kCornerShapeTolerance * diagonal,
                                    kCornerCoordinateTolerance * largest_coordinate);
  double worst = 0.0;
  int worst_corner = 0;
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector3d unit(kCornerX[k] - 0.5, kCornerY[k] - 0.5, kCornerZ[k] - 0.5);
    if (mirrored) unit.z() = -unit.z();
    const Eigen::Vector3d fitted = rotation * unit.cwiseProduct(size) + center;
    const double error = (fitted - corners[k]).norm();
    if (error > worst) {
      worst = error;
      worst_corner = k;
    }
  }
  if (worst > tolerance) {
    throw InputError("corners do not form a rectangular box: corner " +
                     std::to_string(worst_corner) + " is " + format_short(worst) +
                     " m from the best-fit box (tolerance " + format_short(tolerance) +
                     " m)");
  }
  check_center_and_size(center, size);
  check_rotation(rotation);
  return OrientedBox{center, size, rotation};
}

void validate_box(const OrientedBox& box, const std::string& name) {
  try {
    check_center_and_size(box.center, box.size);
    check_rotation(box.rotation);
  } catch (const InputError& error) {
    throw InputError(name + ": " + error.what());
  }
}

}  // namespace aos::geometry
