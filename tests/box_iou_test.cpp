// 3D IoU: analytic values, known failures of other implementations, properties on
// seeded random pairs, Monte Carlo agreement.
#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "geometry/box_iou.h"
#include "geometry/internal/exact_rounding.h"
#include "geometry/oriented_box.h"

namespace aos::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

OrientedBox cube(double x = 0, double y = 0, double z = 0, double side = 1, double yaw = 0) {
  return box_from_yaw({x, y, z}, {side, side, side}, yaw);
}

struct AnalyticCase {
  const char* name;
  OrientedBox a, b;
  double iou;
};

void PrintTo(const AnalyticCase& c, std::ostream* os) { *os << c.name; }

class AnalyticIou : public testing::TestWithParam<AnalyticCase> {};

TEST_P(AnalyticIou, ExactAndFastMatchTheClosedForm) {
  const AnalyticCase& c = GetParam();
  const IouResult exact = box_iou_exact(c.a, c.b);
  const IouResult fast = box_iou_fast(c.a, c.b);
  EXPECT_NEAR(exact.iou, c.iou, 1e-15) << c.name;
  EXPECT_NEAR(fast.iou, c.iou, 1e-12) << c.name;
  EXPECT_NEAR(exact.intersection_volume + exact.union_volume, c.a.volume() + c.b.volume(),
              1e-12);
}

// The same pairs under a common general rotation and offset: no box is yaw-only any more,
// so the fast method runs its general kernel, and shared faces match only up to rounding.
TEST_P(AnalyticIou, FastMatchesTheClosedFormUnderACommonRotation) {
  const AnalyticCase& c = GetParam();
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(0.7, -0.2, 0.5, 0.3).normalized().toRotationMatrix();
  const Eigen::Vector3d offset(3.0, -1.5, 0.25);
  auto rotate = [&](const OrientedBox& box) {
    return box_from_rotation(R * box.center + offset, box.size, R * box.rotation);
  };
  const OrientedBox a = rotate(c.a), b = rotate(c.b);
  // Rotating rounds the inputs: 1e-13 m on a 1 km offset moves the 1 cm cubes' IoU by
  // 8e-12, so the closed form holds to 1e-10 and fast is held to exact.
  const double exact = box_iou_exact(a, b).iou;
  EXPECT_NEAR(exact, c.iou, 1e-10) << c.name;
  EXPECT_NEAR(box_iou_fast(a, b).iou, exact, 1e-12) << c.name;
  EXPECT_NEAR(box_iou_fast(b, a).iou, exact, 1e-12) << c.name;
}

INSTANTIATE_TEST_SUITE_P(
    Table, AnalyticIou,
    testing::Values(
        AnalyticCase{"identical", cube(), cube(), 1.0},
        AnalyticCase{"shift_half_x", cube(), cube(0.5), 1.0 / 3.0},
        AnalyticCase{"shift_half_xy", cube(), cube(0.5, 0.5), 1.0 / 7.0},
        AnalyticCase{"shift_half_xyz", cube(), cube(0.5, 0.5, 0.5), 1.0 / 15.0},
        AnalyticCase{"shift_0.6_x_is_success_threshold", cube(), cube(0.6), 0.25},
        AnalyticCase{"shift_0.2_x", cube(), cube(0.2), 0.8 / 1.2},
        AnalyticCase{"rotated_45_same_centre", cube(), cube(0, 0, 0, 1, kPi / 4),
                     1.0 / std::sqrt(2.0)},
        AnalyticCase{"nested_half_size", cube(), cube(0, 0, 0, 0.5), 1.0 / 8.0},
        AnalyticCase{"nested_half_size_in_corner", cube(), cube(0.25, 0.25, 0.25, 0.5),
                     1.0 / 8.0},
        AnalyticCase{"touching_faces", cube(), cube(1.0), 0.0},
        AnalyticCase{"touching_edge", cube(), cube(1.0, 1.0), 0.0},
        AnalyticCase{"touching_rotated_corner", cube(),
                     cube(0.5 + std::sqrt(0.5), 0, 0, 1, kPi / 4), 0.0},
        AnalyticCase{"disjoint", cube(), cube(3, 0, 0), 0.0},
        AnalyticCase{"identical_rotated", cube(0.3, -2, 5, 1.7, 0.7),
                     cube(0.3, -2, 5, 1.7, 0.7), 1.0},
        AnalyticCase{"thin_1cm_slabs_half_overlap",
                     box_from_yaw({0, 0, 0}, {1, 0.01, 1}, 0.3),
                     box_from_yaw({0, 0.005, 0}, {1, 0.01, 1}, 0.3), 1.0 / 3.0},
        AnalyticCase{"km_offset_shift_half", cube(1000, 0, -1000, 1), cube(1000.5, 0, -1000, 1),
                     1.0 / 3.0},
        // 1000.005 is stored as 1000.00499999999999545: the exact IoU is that of the
        // stored shift (an exact difference by Sterbenz' lemma), not of 0.005.
        AnalyticCase{"km_offset_1cm_cubes", cube(1000, 1000, 1000, 0.01),
                     cube(1000.005, 1000, 1000, 0.01),
                     (0.01 - (1000.005 - 1000.0)) / (0.01 + (1000.005 - 1000.0))}),
    [](const testing::TestParamInfo<AnalyticCase>& info) {
      std::string name = info.param.name;
      for (char& ch : name) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return name;
    });

TEST(BoxIouExact, ShiftedCubesAreCorrectlyRounded) {
  // Shift d = i/32 is a binary fraction, so IoU = (1-d)/(1+d) = (32-i)/(32+i) and the
  // correctly rounded result is the IEEE quotient of two exact integers.
  for (int i = 0; i <= 32; ++i) {
    const double d = i / 32.0;
    const double expected = static_cast<double>(32 - i) / static_cast<double>(32 + i);
    EXPECT_EQ(box_iou_exact(cube(), cube(d)).iou, expected) << "d = " << d;
    EXPECT_NEAR(box_iou_fast(cube(), cube(d)).iou, expected, 1e-12) << "d = " << d;
  }
}

TEST(BoxIouExact, SuccessThresholdIsExact) {
  // 0.6 is not a binary fraction, so 0.25 exactly needs exact arithmetic on the stored
  // double 0.59999999999999998; the result rounds to the double nearest the true value.
  const IouResult r = box_iou_exact(cube(), cube(0.6));
  EXPECT_NEAR(r.iou, 0.25, 1e-16);
  const IouResult quarter = box_iou_exact(cube(), cube(0.5, 0, 0, 1));
  EXPECT_EQ(quarter.iou, 1.0 / 3.0);  // correctly rounded 1/3
  EXPECT_EQ(quarter.intersection_volume, 0.5);
  EXPECT_EQ(quarter.union_volume, 1.5);
}

OrientedBox corner_box(const std::array<std::array<double, 3>, 8>& points,
                       const std::array<int, 8>& order = {0, 1, 2, 3, 4, 5, 6, 7}) {
  std::array<Eigen::Vector3d, 8> corners;
  for (int k = 0; k < 8; ++k) {
    const auto& p = points[order[k]];
    corners[k] = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  return box_from_corners(corners);
}

// pytorch3d issue 1054: unit cube vs shifted (0.5, 0.5, 0) gave 0.1627, not 0.25.
TEST(KnownFailures, Pytorch3d1054CoplanarFacesQuarterVolume) {
  const OrientedBox a = cube(0.5, 0.5, 0.5);
  const OrientedBox b = cube(1.0, 1.0, 0.5);
  EXPECT_EQ(box_iou_exact(a, b).intersection_volume, 0.25);
  EXPECT_NEAR(box_iou_fast(a, b).intersection_volume, 0.25, 1e-14);
  EXPECT_NEAR(box_iou_fast(a, b).iou, 1.0 / 7.0, 1e-14);
}

// pytorch3d issue 1082: float32 corners with coplanar z faces gave IoU 1.238.
TEST(KnownFailures, Pytorch3d1082IouAboveOne) {
  const OrientedBox a = corner_box({{{19.7804, -4.8337, -1.2441},
                                     {24.3597, -4.8431, -1.2441},
                                     {24.3648, -2.3689, -1.2441},
                                     {19.7855, -2.3595, -1.2441},
                                     {19.7804, -4.8337, 0.8192},
                                     {24.3597, -4.8431, 0.8192},
                                     {24.3648, -2.3689, 0.8192},
                                     {19.7855, -2.3595, 0.8192}}});
  const OrientedBox b = corner_box({{{19.8159, -4.8659, -1.2500},
                                     {24.4267, -4.8794, -1.2500},
                                     {24.4341, -2.3641, -1.2500},
                                     {19.8233, -2.3506, -1.2500},
                                     {19.8159, -4.8659, 0.8500},
                                     {24.4267, -4.8794, 0.8500},
                                     {24.4341, -2.3641, 0.8500},
                                     {19.8233, -2.3506, 0.8500}}});
  const IouResult exact = box_iou_exact(a, b);
  EXPECT_GT(exact.iou, 0.85);  // nearly the same box, a slightly inside b
  EXPECT_LE(exact.iou, 1.0);
  EXPECT_LE(exact.intersection_volume, std::min(a.volume(), b.volume()) + 1e-12);
  EXPECT_NEAR(box_iou_fast(a, b).iou, exact.iou, 1e-9);
}

// pytorch3d issue 1287: nearly identical cuboids listed in another corner order.
TEST(KnownFailures, Pytorch3d1287NearlyIdenticalBoxes) {
  const std::array<int, 8> order = {3, 1, 0, 2, 7, 5, 4, 6};
  const OrientedBox a = corner_box({{{-34.67156, -2.65437, -0.95367},
                                     {-34.67156, -2.65437, 0.96941},
                                     {-33.94158, -4.51639, -0.95367},
                                     {-33.94158, -4.51639, 0.96941},
                                     {-39.48952, -4.54319, -0.95367},
                                     {-39.48952, -4.54319, 0.96941},
                                     {-38.75954, -6.40521, -0.95367},
                                     {-38.75954, -6.40521, 0.96941}}},
                                   order);
  const OrientedBox b = corner_box({{{-34.67158, -2.65437, -0.95368},
                                     {-34.67158, -2.65437, 0.96939},
                                     {-33.94159, -4.51638, -0.95368},
                                     {-33.94159, -4.51638, 0.96939},
                                     {-39.48953, -4.54321, -0.95368},
                                     {-39.48953, -4.54321, 0.96939},
                                     {-38.75954, -6.40523, -0.95368},
                                     {-38.75954, -6.40523, 0.96939}}},
                                   order);
  const IouResult exact = box_iou_exact(a, b);
  EXPECT_GT(exact.iou, 0.999);
  EXPECT_LE(exact.iou, 1.0);
  EXPECT_NEAR(box_iou_fast(a, b).iou, exact.iou, 1e-9);
}

// pytorch3d issue 1771 (IoU 1.17 with a small eps): boxes sharing faces under a general
// 3D rotation, so that the shared planes are equal only up to rounding.
TEST(KnownFailures, Pytorch3d1771SharedFacesUnderGeneralRotation) {
  const Eigen::Vector4d q(0.8, 0.3, -0.4, 0.33);
  const OrientedBox a = box_from_quaternion({4.2, 1.1, -7.3}, {2.0, 0.7, 1.3}, q);
  for (const double shift : {0.0, 0.25, 0.5, 1.0, 1.5, 2.0}) {
    // Shift along A's first axis: four faces stay coplanar, two are parallel.
    OrientedBox b = a;
    b.center += shift * a.rotation.col(0);
    const double expected = shift >= 2.0 ? 0.0 : (2.0 - shift) / (2.0 + shift);
    const IouResult exact = box_iou_exact(a, b);
    const IouResult fast = box_iou_fast(a, b);
    EXPECT_NEAR(exact.iou, expected, 1e-12) << "shift " << shift;
    EXPECT_NEAR(fast.iou, exact.iou, 1e-9) << "shift " << shift;
    EXPECT_LE(fast.iou, 1.0);
  }
}

// VoteNet's box3d_iou returned 1.49 for identical boxes.
TEST(KnownFailures, VoteNetIdenticalBoxesAreOne) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-kPi, kPi);
  for (int i = 0; i < 50; ++i) {
    const OrientedBox box = box_from_yaw({1.5, 0.4, -2.0}, {0.8, 0.4, 1.9}, uniform(rng));
    EXPECT_EQ(box_iou_exact(box, box).iou, 1.0);
    EXPECT_NEAR(box_iou_fast(box, box).iou, 1.0, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Properties on seeded random pairs.

struct RandomPairs {
  explicit RandomPairs(uint64_t seed) : rng(seed) {}
  std::mt19937_64 rng;

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  OrientedBox random_box(bool yaw_only) {
    const Eigen::Vector3d center(uniform(-0.8, 0.8), uniform(-0.8, 0.8), uniform(-0.8, 0.8));
    const Eigen::Vector3d size(uniform(0.2, 2.0), uniform(0.2, 2.0), uniform(0.2, 2.0));
    if (yaw_only) return box_from_yaw(center, size, uniform(-kPi, kPi));
    std::normal_distribution<double> normal;
    const Eigen::Vector4d q(normal(rng), normal(rng), normal(rng), normal(rng));
    return box_from_quaternion(center, size, q);
  }
  // A pair that stresses degeneracies a third of the time: B is A moved along A's own
  // axes by multiples of a quarter of its size, or resized along one axis.
  std::pair<OrientedBox, OrientedBox> next(int index) {
    const bool yaw_only = index % 2 == 0;
    OrientedBox a = random_box(yaw_only);
    if (index % 3 != 0) return {a, random_box(yaw_only)};
    OrientedBox b = a;
    for (int axis = 0; axis < 3; ++axis) {
      const int quarters = static_cast<int>(uniform(-4, 5));
      b.center += 0.25 * quarters * a.size[axis] * a.rotation.col(axis);
    }
    if (index % 2 == 1) b.size[index % 3] *= 0.5;
    return {a, b};
  }
};

Eigen::Isometry3d random_rigid_motion(RandomPairs& r) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(r.rng), normal(r.rng), normal(r.rng), normal(r.rng));
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(r.uniform(-50, 50), r.uniform(-50, 50), r.uniform(-50, 50));
  return X;
}

OrientedBox moved(const OrientedBox& box, const Eigen::Isometry3d& X) {
  return OrientedBox{X * box.center, box.size, X.linear() * box.rotation};
}

TEST(BoxIouProperties, FastAgreesWithExactSymmetricAndBounded) {
  RandomPairs pairs(2024);
  double worst = 0.0;
  int overlapping = 0;
  for (int i = 0; i < 3000; ++i) {
    const auto [a, b] = pairs.next(i);
    const IouResult exact = box_iou_exact(a, b);
    const IouResult fast = box_iou_fast(a, b);
    ASSERT_GE(fast.iou, 0.0);
    ASSERT_LE(fast.iou, 1.0);
    ASSERT_GE(exact.iou, 0.0);
    ASSERT_LE(exact.iou, 1.0);
    worst = std::max(worst, std::abs(exact.iou - fast.iou));
    ASSERT_NEAR(fast.iou, exact.iou, 1e-9) << "pair " << i;
    ASSERT_NEAR(box_iou_fast(b, a).iou, fast.iou, 1e-12) << "pair " << i;
    ASSERT_NEAR(box_iou_exact(b, a).iou, exact.iou, 1e-15) << "pair " << i;
    if (exact.iou > 0.0) ++overlapping;
  }
  EXPECT_GT(overlapping, 1500);  // the sample really exercises overlaps
  RecordProperty("max_abs_fast_minus_exact", std::to_string(worst));
}

// Two independent exact algorithms (integer/MPFR-certified and plain rationals in A's
// normalised frame) must return the same correctly rounded doubles.
TEST(BoxIouExact, MatchesTheRationalReferenceBitForBit) {
  RandomPairs pairs(77);
  for (int i = 0; i < 1500; ++i) {
    const auto [a, b] = pairs.next(i);
    const IouResult fast_exact = box_iou_exact(a, b);
    const IouResult reference = internal::box_iou_exact_reference(a, b);
    ASSERT_EQ(fast_exact.iou, reference.iou) << "pair " << i;
    ASSERT_EQ(fast_exact.intersection_volume, reference.intersection_volume) << "pair " << i;
    ASSERT_EQ(fast_exact.union_volume, reference.union_volume) << "pair " << i;
  }
}

TEST(BoxIouProperties, InvariantUnderCommonRigidMotionAndScale) {
  RandomPairs pairs(99);
  for (int i = 0; i < 1000; ++i) {
    const auto [a, b] = pairs.next(i);
    const double reference = box_iou_exact(a, b).iou;
    const Eigen::Isometry3d X = random_rigid_motion(pairs);
    EXPECT_NEAR(box_iou_fast(moved(a, X), moved(b, X)).iou, reference, 1e-9) << i;
    EXPECT_NEAR(box_iou_exact(moved(a, X), moved(b, X)).iou, reference, 1e-9) << i;
    const double scale = pairs.uniform(0.01, 100.0);
    OrientedBox sa = a, sb = b;
    sa.center *= scale, sa.size *= scale;
    sb.center *= scale, sb.size *= scale;
    EXPECT_NEAR(box_iou_fast(sa, sb).iou, reference, 1e-9) << i;
    EXPECT_NEAR(box_iou_exact(sa, sb).iou, reference, 1e-12) << i;
  }
}

TEST(BoxIouProperties, MonteCarloEstimateAgreesWithinItsStandardError) {
  RandomPairs pairs(5);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  constexpr int kSamples = 20000;
  int checked = 0;
  for (int i = 0; i < 40; ++i) {
    const auto [a, b] = pairs.next(3 * i + 1);
    const IouResult exact = box_iou_exact(a, b);
    // Fraction of A inside B, sampled uniformly in A.
    int inside = 0;
    for (int s = 0; s < kSamples; ++s) {
      const Eigen::Vector3d p_A(unit(rng) * a.size.x(), unit(rng) * a.size.y(),
                                unit(rng) * a.size.z());
      const Eigen::Vector3d p_W = a.rotation * p_A + a.center;
      const Eigen::Vector3d p_B = b.rotation.transpose() * (p_W - b.center);
      if ((p_B.cwiseAbs().array() <= 0.5 * b.size.array()).all()) ++inside;
    }
    const double fraction = static_cast<double>(inside) / kSamples;
    const double standard_error = std::sqrt(fraction * (1 - fraction) / kSamples);
    const double estimated = fraction * a.volume();
    EXPECT_NEAR(estimated, exact.intersection_volume,
                4.5 * standard_error * a.volume() + 1e-12)
        << "pair " << i;
    ++checked;
  }
  EXPECT_EQ(checked, 40);
}

TEST(BoxIouFast, NeverLeavesTheUnitIntervalOnNearDegeneratePairs) {
  // Tiny perturbations around shared faces: where double clipping implementations
  // return IoU > 1 or lose faces.
  RandomPairs pairs(3);
  for (int i = 0; i < 2000; ++i) {
    const OrientedBox a = pairs.random_box(i % 2 == 0);
    OrientedBox b = a;
    const double eps = std::pow(10.0, -pairs.uniform(8, 16));
    b.center += eps * Eigen::Vector3d(pairs.uniform(-1, 1), pairs.uniform(-1, 1),
                                      pairs.uniform(-1, 1));
    const IouResult fast = box_iou_fast(a, b);
    ASSERT_GE(fast.iou, 0.0);
    ASSERT_LE(fast.iou, 1.0);
    ASSERT_NEAR(fast.iou, box_iou_exact(a, b).iou, 1e-9) << "pair " << i << " eps " << eps;
  }
}

// Found by tests/bench/iou_adversarial: B turned by 1e-11 .. 1e-7 rad against A leaves
// faces nearly coplanar but not shared, where the double cross-sections are
// ill-conditioned (errors up to 3.5e-5 before such pairs went to the exact method).
TEST(BoxIouFast, NearlyCoplanarTurnedFacesAgreeWithExact) {
  const OrientedBox a = box_from_quaternion({0.1, -0.2, 0.3}, {1.3, 0.7, 1.9}, {0.9, 0.2, -0.3, 0.25});
  for (const double angle : {1e-11, 1e-10, 1e-9, 1e-8, 1e-7}) {
    OrientedBox b = a;
    b.rotation = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.3, 0.5, 0.8).normalized()).toRotationMatrix() * a.rotation;
    b.center += Eigen::Vector3d(1.0, -2.0, 0.5) * angle;
    EXPECT_NEAR(box_iou_fast(a, b).iou, box_iou_exact(a, b).iou, 1e-9) << "angle " << angle;
  }
}

// Also from the adversarial run: a 1.1 um sheet against a 1.4 m box, IoU ~7e-8, off by
// 9e-9 when computed in the sheet's frame; the smaller box's frame keeps it to 1e-9.
TEST(BoxIouFast, SizesManyOrdersApartAgreeWithExact) {
  const OrientedBox sheet = box_from_quaternion({0, 0, 0}, {0.0019634069796059016, 1458.3547812554095, 1.1002804613195837e-06},
                                                {0.74273616560878508, 0, -0.66958419059649199, 0});
  const OrientedBox block =
      box_from_quaternion({-0.00022075280344012468, 411.43999345998122, -2.5527826418233803e-07},
                          {6.4292091699487725e-05, 0.0065789066531597518, 1.4306498837218415},
                          {0.55011212279780319, 0.56760575430105442, -0.096252680388004885, 0.60492626125284898});
  const double exact = box_iou_exact(sheet, block).iou;
  EXPECT_NEAR(box_iou_fast(sheet, block).iou, exact, 1e-9);
  EXPECT_NEAR(box_iou_fast(block, sheet).iou, exact, 1e-9);
}

}  // namespace
}  // namespace aos::geometry
