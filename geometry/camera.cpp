#include "geometry/camera.h"

#include <cmath>

namespace aos::geometry {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double PinholeCamera::tan_half_hfov() const { return std::tan(0.5 * hfov_deg * kPi / 180.0); }

double PinholeCamera::tan_half_vfov() const {
  return tan_half_hfov() * static_cast<double>(height) / static_cast<double>(width);
}

double PinholeCamera::focal_px() const { return 0.5 * width / tan_half_hfov(); }

bool PinholeCamera::in_view(const Eigen::Vector3d& p_C) const {
  if (!(p_C.z() > 1e-9)) return false;
  return std::abs(p_C.x()) <= p_C.z() * tan_half_hfov() &&
         std::abs(p_C.y()) <= p_C.z() * tan_half_vfov();
}

Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position_W, double yaw_rad,
                              double horizon_rad) {
  const double sy = std::sin(yaw_rad), cy = std::cos(yaw_rad);
  const double sh = std::sin(horizon_rad), ch = std::cos(horizon_rad);
  const Eigen::Vector3d forward(sy * ch, -sh, cy * ch);
  const Eigen::Vector3d up(sy * sh, ch, cy * sh);
  const Eigen::Vector3d down = -up;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear().col(0) = down.cross(forward);  // x = y x z
  X_WC.linear().col(1) = down;
  X_WC.linear().col(2) = forward;
  X_WC.translation() = position_W;
  return X_WC;
}

}  // namespace aos::geometry
