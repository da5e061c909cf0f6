#include "src/detect/region_features.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "src/common/error.h"

namespace aos::detect {

const std::array<std::string_view, kRegionFeatureCount>& region_feature_names() {
  static const std::array<std::string_view, kRegionFeatureCount> names = {
      "log_pixels", "mean_depth_m", "log_area_m2", "pca_sd1_m", "pca_sd2_m", "pca_sd3_m",
      "pca_ratio21", "pca_ratio31", "y_min_m", "y_max_m", "height_m", "y_mean_m",
      "xz_sd1_m", "xz_sd2_m", "xz_ratio", "aabb_diag_m", "frac_up", "frac_down",
      "frac_horizontal", "mean_ny", "normal_concentration", "normal_spread", "mean_r", "mean_g",
      "mean_b", "sd_r", "sd_g", "sd_b", "hue0", "hue1",
      "hue2", "hue3", "hue4", "hue5", "hue6", "hue7",
      "low_saturation", "value_dark", "value_mid", "value_bright", "gradient", "grad_horizontal",
      "grad_vertical", "grad_diag", "grad_antidiag", "boundary_border", "boundary_behind", "boundary_rests",
      "bbox_width", "bbox_height", "fill", "log_segments"};
  return names;
}

RegionFeatures region_features(const RegionStats& s, const Eigen::Vector3f& camera_W, int width, int height) {
  RegionFeatures f{};
  const double n = std::max(1.0, s.pixels);
  const Eigen::Vector3d mean = s.p_sum / n;
  Eigen::Matrix3d cov = s.pp_sum / n - mean * mean.transpose();
  cov = 0.5 * (cov + cov.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0);  // ascending
  const double sd1 = std::sqrt(ev(2)), sd2 = std::sqrt(ev(1)), sd3 = std::sqrt(ev(0));
  const double cxx = cov(0, 0), czz = cov(2, 2), cxz = cov(0, 2);
  const double tr = cxx + czz, det = cxx * czz - cxz * cxz;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double h1 = std::sqrt(std::max(0.0, 0.5 * tr + disc)), h2 = std::sqrt(std::max(0.0, 0.5 * tr - disc));
  const float dx = s.x_max - s.x_min, dz = s.z_max - s.z_min;
  int k = 0;
  f[k++] = static_cast<float>(std::log(n));
  f[k++] = static_cast<float>(s.depth_sum / n);
  f[k++] = static_cast<float>(std::log(std::max(1e-6, s.area_m2)));
  f[k++] = static_cast<float>(sd1);
  f[k++] = static_cast<float>(sd2);
  f[k++] = static_cast<float>(sd3);
  f[k++] = static_cast<float>(sd2 / std::max(1e-6, sd1));
  f[k++] = static_cast<float>(sd3 / std::max(1e-6, sd1));
  f[k++] = s.y_min;
  f[k++] = s.y_max;
  f[k++] = s.y_max - s.y_min;
  f[k++] = static_cast<float>(mean.y());
  f[k++] = static_cast<float>(h1);
  f[k++] = static_cast<float>(h2);
  f[k++] = static_cast<float>(h2 / std::max(1e-6, h1));
  f[k++] = std::sqrt(dx * dx + dz * dz);
  f[k++] = static_cast<float>(s.up / n);
  f[k++] = static_cast<float>(s.down / n);
  f[k++] = static_cast<float>(s.horizontal / n);
  f[k++] = static_cast<float>(s.ny_sum / n);
  // Horizontal normal directions: their resultant's length over the sum of lengths (1 for a
  // flat face, ~0 for a cylinder seen around), and the scatter's eigenvalue ratio.
  f[k++] = static_cast<float>(std::hypot(s.nx_sum, s.nz_sum) / std::max(1e-6, s.nh_len_sum));
  {
    const double a = s.nxx_sum / n, c = s.nzz_sum / n, b = s.nxz_sum / n;
    const double t = a + c, d = a * c - b * b, q = std::sqrt(std::max(0.0, 0.25 * t * t - d));
    f[k++] = static_cast<float>((0.5 * t - q) / std::max(1e-6, 0.5 * t + q));
  }
  const Eigen::Vector3d rgb = s.rgb_sum / n;
  const Eigen::Vector3d var = (s.rgb2_sum / n - rgb.cwiseProduct(rgb)).cwiseMax(0.0);
  for (int c = 0; c < 3; ++c) f[k++] = static_cast<float>(rgb(c));
  for (int c = 0; c < 3; ++c) f[k++] = static_cast<float>(std::sqrt(var(c)));
  for (int c = 0; c < 8; ++c) f[k++] = static_cast<float>(s.hue[c] / n);
  f[k++] = static_cast<float>(s.low_saturation / n);
  for (int c = 0; c < 3; ++c) f[k++] = static_cast<float>(s.value[c] / n);
  f[k++] = static_cast<float>(s.gradient_sum / n);
  const double g = std::max(1e-9, s.gradient_sum);
  for (int c = 0; c < 4; ++c) f[k++] = static_cast<float>(s.gradient_orientation[c] / g);
  const double b = std::max(1.0, s.boundary);
  f[k++] = static_cast<float>(s.boundary_border / b);
  f[k++] = static_cast<float>(s.boundary_behind / b);
  f[k++] = static_cast<float>(s.boundary_rests / b);
  const double bw = std::max(1, s.u_max - s.u_min + 1), bh = std::max(1, s.v_max - s.v_min + 1);
  f[k++] = static_cast<float>(bw / width);
  f[k++] = static_cast<float>(bh / height);
  f[k++] = static_cast<float>(n / (bw * bh));
  f[k++] = static_cast<float>(std::log(std::max(1, s.segments)));
  (void)camera_W;
  AOS_DEMAND(k == kRegionFeatureCount);
  return f;
}

}  // namespace aos::detect
