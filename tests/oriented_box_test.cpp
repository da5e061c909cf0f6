// Oriented boxes: conventions, corner order, corner round trips and bad input texts.
#include <cmath>
#include <functional>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "geometry/box_iou.h"
#include "geometry/oriented_box.h"
#include "src/common/error.h"

namespace aos::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(OrientedBox, YawRotatesForwardTowardsPlusX) {
  const Eigen::Matrix3d r = yaw_rotation(kPi / 2);
  EXPECT_TRUE((r * Eigen::Vector3d(0, 0, 1)).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE((r * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_EQ(r(1, 1), 1.0);
}

TEST(OrientedBox, CornersFollowPytorch3dOrder) {
  const OrientedBox box = box_from_yaw({1, 2, 3}, {2, 4, 6}, 0.0);
  const auto c = box.corners();
  EXPECT_EQ(c[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(c[1], Eigen::Vector3d(2, 0, 0));
  EXPECT_EQ(c[2], Eigen::Vector3d(2, 4, 0));
  EXPECT_EQ(c[3], Eigen::Vector3d(0, 4, 0));
  EXPECT_EQ(c[4], Eigen::Vector3d(0, 0, 6));
  EXPECT_EQ(c[6], Eigen::Vector3d(2, 4, 6));
  EXPECT_DOUBLE_EQ(box.volume(), 48.0);
}

TEST(OrientedBox, QuaternionIsNormalisedHamiltonActive) {
  // 90 deg about +z: (w, x, y, z) = (cos 45, 0, 0, sin 45), scaled by 3.
  const double h = std::sqrt(0.5);
  const OrientedBox box = box_from_quaternion({0, 0, 0}, {1, 1, 1}, {3 * h, 0, 0, 3 * h});
  EXPECT_TRUE((box.rotation * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(0, 1, 0)));
}

TEST(OrientedBox, CornersRoundTripIncludingMirroredOrder) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 200; ++i) {
    const OrientedBox box = box_from_quaternion(
        {normal(rng), normal(rng), normal(rng)},
        {0.1 + std::abs(normal(rng)), 0.1 + std::abs(normal(rng)), 0.1 + std::abs(normal(rng))},
        {normal(rng), normal(rng), normal(rng), normal(rng)});
    auto corners = box.corners();
    const OrientedBox back = box_from_corners(corners);
    EXPECT_TRUE(back.center.isApprox(box.center, 1e-12));
    EXPECT_TRUE(back.size.isApprox(box.size, 1e-12));
    EXPECT_TRUE(back.rotation.isApprox(box.rotation, 1e-12));
    // Mirrored order (swap the two z layers): same point set.
    std::array<Eigen::Vector3d, 8> mirrored;
    for (int k = 0; k < 4; ++k) mirrored[k] = corners[k + 4], mirrored[k + 4] = corners[k];
    const OrientedBox m = box_from_corners(mirrored);
    EXPECT_TRUE(m.center.isApprox(box.center, 1e-12));
    EXPECT_TRUE(m.size.isApprox(box.size, 1e-12));
    EXPECT_NEAR(m.rotation.determinant(), 1.0, 1e-12);
  }
}

TEST(OrientedBox, Float32CornersRoundedTo4SignificantDigitsAreAccepted) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> centre(-30, 30), size(0.05, 3), yaw(-kPi, kPi);
  auto round_sig = [](double x, int digits) {
    if (x == 0) return 0.0;
    const double scale = std::pow(10.0, digits - 1 - std::floor(std::log10(std::abs(x))));
    return static_cast<double>(static_cast<float>(std::round(x * scale) / scale));
  };
  for (int i = 0; i < 2000; ++i) {
    const OrientedBox box =
        box_from_yaw({centre(rng), centre(rng), centre(rng)}, {size(rng), size(rng), size(rng)}, yaw(rng));
    auto corners = box.corners();
    for (auto& c : corners)
      for (int k = 0; k < 3; ++k) c[k] = round_sig(c[k], 4);
    EXPECT_EQ(error_of([&] { box_from_corners(corners); }), "<no error>")
        << "box " << i << " size " << box.size.transpose();
  }
}

TEST(OrientedBox, SkewedCornersAreRejected) {
  auto corners = box_from_yaw({0, 0, 0}, {1, 1, 1}, 0.0).corners();
  for (int k : {4, 5, 6, 7}) corners[k].x() += 0.05;  // a 5% shear of the top layer
  EXPECT_EQ(error_of([&] { box_from_corners(corners); }).rfind("corners do not form a rectangular box: corner", 0), 0u);
}

TEST(OrientedBox, BadInputMessagesNameFieldAndValue) {
  EXPECT_EQ(error_of([] { box_from_yaw({0, 0, 0}, {1, -1, 1}, 0); }), "size.y must be > 0, got -1");
  EXPECT_EQ(error_of([] { box_from_yaw({0, 0, 0}, {1, 0, 1}, 0); }), "size.y must be > 0, got 0");
  EXPECT_EQ(error_of([] { box_from_yaw({std::nan(""), 0, 0}, {1, 1, 1}, 0); }),
            "center.x must be finite, got nan");
  EXPECT_EQ(error_of([] { box_from_yaw({0, 0, 0}, {1, 1, HUGE_VAL}, 0); }),
            "size.z must be finite, got inf");
  EXPECT_EQ(error_of([] { box_from_yaw({0, 0, 0}, {1, 1, 1}, -HUGE_VAL); }),
            "yaw must be finite, got -inf");
  EXPECT_EQ(error_of([] { box_from_quaternion({0, 0, 0}, {1, 1, 1}, {0, 0, 0, 0}); }),
            "quaternion must be non-zero, got (0, 0, 0, 0)");
  Eigen::Matrix3d sheared = Eigen::Matrix3d::Identity();
  sheared(0, 1) = 0.01;
  EXPECT_EQ(error_of([&] { box_from_rotation({0, 0, 0}, {1, 1, 1}, sheared); }),
            "rotation is not orthonormal: max |R^T R - I| = 0.01 > 1e-09");
  EXPECT_EQ(error_of([] { box_from_rotation({0, 0, 0}, {1, 1, 1}, -Eigen::Matrix3d::Identity()); }),
            "rotation is a reflection: det(R) = -1");
  OrientedBox bad;
  bad.size.x() = -2;
  EXPECT_EQ(error_of([&] { validate_box(bad, "box a"); }), "box a: size.x must be > 0, got -2");
}

// Found by tests/fuzz/fuzz_box_pairs_csv: a corner at 2e160 m gave an infinite size (its
// edge lengths overflowed), and the exact IoU then aborted inside GMP.
TEST(OrientedBox, CoordinatesAndSizesBeyondTheLimitAreRejected) {
  EXPECT_EQ(error_of([] { box_from_yaw({0, 0, 0}, {1, 1e300, 1}, 0); }), "size.y must be within +-1e+09 m, got 1e+300");
  EXPECT_EQ(error_of([] { box_from_yaw({0, -2e9, 0}, {1, 1, 1}, 0); }), "center.y must be within +-1e+09 m, got -2e+09");
  std::array<Eigen::Vector3d, 8> corners = box_from_yaw({0, 0, 0}, {1, 2, 3}, 0.3).corners();
  corners[4].x() = 1.98e160;
  EXPECT_EQ(error_of([&] { box_from_corners(corners); }), "corner 4 must be within +-1e+09 m, got 1.98e+160");
  const OrientedBox far = box_from_yaw({1e9, 0, 0}, {1e9, 1e9, 1e9}, 0.0);  // the limit itself is fine
  EXPECT_EQ(box_iou_exact(far, far).iou, 1.0);
  EXPECT_EQ(box_iou_fast(far, far).iou, 1.0);
}

}  // namespace
}  // namespace aos::geometry
