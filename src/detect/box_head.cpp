#include "src/detect/box_head.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "src/common/error.h"

namespace aos::detect {

namespace {

Eigen::Vector2d rotate(const Eigen::Vector2d& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

geometry::OrientedBox make_box(const Eigen::Vector2d& c_xz, double cy, const Eigen::Vector2d& axis_u, double size_u,
                               double size_h, double size_w) {
  geometry::OrientedBox box;
  box.center = Eigen::Vector3d(c_xz.x(), cy, c_xz.y());
  box.size = Eigen::Vector3d(std::clamp(size_u, 0.01, 4.0), std::clamp(size_h, 0.005, 4.0), std::clamp(size_w, 0.01, 4.0));
  // Local x along u: R_y(yaw) e_x = (cos yaw, 0, -sin yaw).
  box.rotation = geometry::yaw_rotation(std::atan2(-axis_u.y(), axis_u.x()));
  return box;
}

}  // namespace

RegionFrame region_frame(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3f& camera_W,
                         double base_trim) {
  AOS_DEMAND(!points_W.empty());
  thread_local std::vector<cv::Point2f> footprint;
  footprint.clear();
  RegionFrame f;
  f.y_min = 1e9, f.y_max = -1e9;
  for (const Eigen::Vector3f& p : points_W) {
    footprint.emplace_back(p.x(), p.z());
    f.y_min = std::min(f.y_min, static_cast<double>(p.y()));
    f.y_max = std::max(f.y_max, static_cast<double>(p.y()));
  }
  if (base_trim > 0.0 && f.y_max - f.y_min > 0.05) {
    const double floor = f.y_min + base_trim * (f.y_max - f.y_min);
    thread_local std::vector<cv::Point2f> above;
    above.clear();
    for (const Eigen::Vector3f& p : points_W) {
      if (p.y() >= floor) above.emplace_back(p.x(), p.z());
    }
    if (above.size() >= 3) footprint.swap(above);
  }
  const cv::RotatedRect rect = cv::minAreaRect(footprint);
  cv::Point2f corners[4];
  rect.points(corners);
  Eigen::Vector2d e1(corners[1].x - corners[0].x, corners[1].y - corners[0].y);
  Eigen::Vector2d e2(corners[2].x - corners[1].x, corners[2].y - corners[1].y);
  double l1 = e1.norm(), l2 = e2.norm();
  if (l1 < 1e-9 && l2 < 1e-9) e1 = Eigen::Vector2d::UnitX(), l1 = 0, e2 = Eigen::Vector2d::UnitY(), l2 = 0;
  else if (l1 < 1e-9) e1 = Eigen::Vector2d(e2.y(), -e2.x()) / l2, e2 /= l2;
  else if (l2 < 1e-9) e1 /= l1, e2 = Eigen::Vector2d(-e1.y(), e1.x());
  else e1 /= l1, e2 /= l2;
  f.center_xz = Eigen::Vector2d(rect.center.x, rect.center.y);
  const Eigen::Vector2d cam(camera_W.x(), camera_W.z());
  Eigen::Vector2d view = f.center_xz - cam;
  f.range_m = view.norm();
  view = f.range_m > 1e-9 ? Eigen::Vector2d(view / f.range_m) : Eigen::Vector2d::UnitX();
  const bool first = std::abs(e1.dot(view)) >= std::abs(e2.dot(view));
  f.axis_u = first ? e1 : e2;
  f.extent_u = first ? l1 : l2;
  f.extent_w = first ? l2 : l1;
  if (f.axis_u.dot(view) < 0) f.axis_u = -f.axis_u;
  f.axis_w = Eigen::Vector2d(-f.axis_u.y(), f.axis_u.x());
  f.elevation = std::atan2(camera_W.y() - 0.5 * (f.y_min + f.y_max), std::max(1e-6, f.range_m));
  return f;
}

RegionFrame proposal_frame(const ProposalGenerator& gen, int k, std::vector<int>& pixels,
                           std::vector<Eigen::Vector3f>& points, double base_trim) {
  gen.proposal_pixels(k, pixels);
  points.clear();
  const size_t stride = std::max<size_t>(1, pixels.size() / 2000);
  for (size_t i = 0; i < pixels.size(); i += stride) points.push_back(gen.points().p_W(pixels[i]));
  return region_frame(points, gen.points().camera_W, base_trim);
}

BoxInputs box_inputs(const RegionFrame& frame, const RegionFeatures& features) {
  BoxInputs x;
  x << 1.0f, static_cast<float>(frame.extent_u), static_cast<float>(frame.extent_w),
      static_cast<float>(frame.y_max - frame.y_min), static_cast<float>(frame.y_min), static_cast<float>(frame.y_max),
      static_cast<float>(frame.range_m), static_cast<float>(frame.elevation), features[45], features[46], features[47],
      features[16];
  return x;
}

BoxLogInputs box_log_inputs(const RegionFrame& frame) {
  return BoxLogInputs(static_cast<float>(std::log(std::max(0.01, frame.extent_u))),
                      static_cast<float>(std::log(std::max(0.01, frame.extent_w))),
                      static_cast<float>(std::log(std::max(0.005, frame.y_max - frame.y_min))));
}

BoxOutputs box_targets(const RegionFrame& frame, const geometry::OrientedBox& truth, const Eigen::Vector3f& mean_log_size) {
  const Eigen::Vector3d gx = truth.rotation.col(0), gz = truth.rotation.col(2);
  Eigen::Vector2d ax(gx.x(), gx.z()), az(gz.x(), gz.z());
  ax.normalize(), az.normalize();
  const bool x_is_u = std::abs(ax.dot(frame.axis_u)) >= std::abs(az.dot(frame.axis_u));
  Eigen::Vector2d g = x_is_u ? ax : az;
  if (g.dot(frame.axis_u) < 0) g = -g;
  const double size_u = x_is_u ? truth.size.x() : truth.size.z();
  const double size_w = x_is_u ? truth.size.z() : truth.size.x();
  const Eigen::Vector2d& u = frame.axis_u;
  const double dtheta = std::atan2(u.x() * g.y() - u.y() * g.x(), u.dot(g));
  const Eigen::Vector2d d = Eigen::Vector2d(truth.center.x(), truth.center.z()) - frame.center_xz;
  BoxOutputs t;
  t << static_cast<float>(d.dot(frame.axis_u)), static_cast<float>(d.dot(frame.axis_w)),
      static_cast<float>(truth.center.y() - 0.5 * (frame.y_min + frame.y_max)),
      static_cast<float>(std::log(size_u) - mean_log_size.x()), static_cast<float>(std::log(size_w) - mean_log_size.y()),
      static_cast<float>(std::log(truth.size.y()) - mean_log_size.z()), static_cast<float>(dtheta);
  return t / static_cast<float>(kBoxOutputScale);
}

geometry::OrientedBox box_from_outputs(const RegionFrame& frame, const BoxOutputs& outputs,
                                       const Eigen::Vector3f& mean_log_size) {
  const Eigen::Matrix<double, kBoxOutputCount, 1> o = outputs.cast<double>() * kBoxOutputScale;
  const Eigen::Vector2d c = frame.center_xz + o(0) * frame.axis_u + o(1) * frame.axis_w;
  const double cy = 0.5 * (frame.y_min + frame.y_max) + o(2);
  const double su = std::exp(std::clamp(o(3) + mean_log_size.x(), -6.0, 2.0));
  const double sw = std::exp(std::clamp(o(4) + mean_log_size.y(), -6.0, 2.0));
  const double sh = std::exp(std::clamp(o(5) + mean_log_size.z(), -6.0, 2.0));
  return make_box(c, cy, rotate(frame.axis_u, std::clamp(o(6), -1.0, 1.0)), su, sh, sw);
}

geometry::OrientedBox frame_box(const RegionFrame& frame) {
  return make_box(frame.center_xz, 0.5 * (frame.y_min + frame.y_max), frame.axis_u, std::max(0.02, frame.extent_u),
                  std::max(0.01, frame.y_max - frame.y_min), std::max(0.02, frame.extent_w));
}

}  // namespace aos::detect
