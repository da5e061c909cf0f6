// The cross-section kernel of box_iou_fast: its vertex-split table against planes that
// realise each split, and its volumes against the slab-clipping kernel (the fast
// method's fallback) on random and degenerate pairs, with each early exit on a known case.
#include <bitset>
#include <cmath>
#include <random>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "geometry/internal/box_iou_core.h"
#include "geometry/internal/box_section_table.h"
#include "geometry/internal/box_section_volume.h"
#include "geometry/internal/double_tolerance.h"
#include "geometry/oriented_box.h"

namespace aos::geometry::internal {
namespace {

// Cube vertex v in [-1,1]^3 (bit g set: coordinate g is +1).
Eigen::Vector3d cube_vertex(int v) {
  return {(v & 1) ? 1.0 : -1.0, (v & 2) ? 1.0 : -1.0, (v & 4) ? 1.0 : -1.0};
}

bool on_common_face(int a0, int a1, int b0, int b1) {
  for (int axis = 0; axis < 3; ++axis) {
    const int bit = 1 << axis;
    const int side = a0 & bit;
    if ((a1 & bit) == side && (b0 & bit) == side && (b1 & bit) == side) return true;
  }
  return false;
}

TEST(BoxSectionTable, ValidExactlyForTheSplitsAPlaneMakes) {
  // Realise splits with random planes n . x > d through the cube.
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> offset(-1.1, 1.1);
  std::set<unsigned> realised;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::Vector3d n(normal(rng), normal(rng), normal(rng));
    const double d = offset(rng) * n.lpNorm<1>();  // |n . x| <= |n|_1 on the cube
    unsigned mask = 0;
    for (int v = 0; v < 8; ++v) mask |= static_cast<unsigned>(n.dot(cube_vertex(v)) > d) << v;
    realised.insert(mask);
  }
  // The 104 threshold functions of three variables, 0 and 255 included.
  EXPECT_EQ(realised.size(), 104u);
  int valid = 0;
  for (unsigned mask = 0; mask < 256; ++mask) {
    const SectionEdges& edges = kSectionTable[mask];
    EXPECT_EQ(edges.valid, realised.count(mask) == 1) << "mask " << std::bitset<8>(mask);
    if (edges.valid) ++valid;
  }
  EXPECT_EQ(valid, 104);
}

TEST(BoxSectionTable, ListsEveryCrossedEdgeOnceAroundThePolygon) {
  for (unsigned mask = 1; mask < 255; ++mask) {
    const SectionEdges& edges = kSectionTable[mask];
    if (!edges.valid) continue;
    std::set<std::pair<int, int>> listed;
    for (int e = 0; e < edges.count; ++e) {
      const int in = edges.inside[e], out = edges.outside[e];
      EXPECT_EQ(std::bitset<8>(in ^ out).count(), 1u) << "not a box edge, mask " << mask;
      EXPECT_FALSE((mask >> in) & 1u) << mask;
      EXPECT_TRUE((mask >> out) & 1u) << mask;
      listed.insert({in, out});
      const int next = (e + 1) % edges.count;
      EXPECT_TRUE(on_common_face(in, out, edges.inside[next], edges.outside[next]))
          << "consecutive edges " << e << ", " << next << " share no face, mask " << mask;
    }
    std::set<std::pair<int, int>> crossed;
    for (int v = 0; v < 8; ++v) {
      for (int g = 0; g < 3; ++g) {
        const int w = v ^ (1 << g);
        if (!((mask >> v) & 1u) && ((mask >> w) & 1u)) crossed.insert({v, w});
      }
    }
    EXPECT_EQ(listed, crossed) << "mask " << mask;
    EXPECT_GE(edges.count, 3);
    EXPECT_LE(edges.count, 6);
  }
  EXPECT_EQ(kSectionTable[0].count, 0);
  EXPECT_EQ(kSectionTable[255].count, 0);
}

// ---------------------------------------------------------------------------
// Volumes.

constexpr double kPi = 3.14159265358979323846;

double slab_volume3(const double (&m)[3][3], const double (&c)[3]) {
  IouScratch<double> scratch;
  double det = 0.0;
  intersection_volume3<double, DoubleTolerance>(m, c, scratch, det);
  return scratch.volume3;
}

double section_volume3_of(const OrientedBox& a, const OrientedBox& b) {
  double m[3][3], c[3];
  normalised_frame(a, b, m, c);
  double volume3 = -1.0;
  EXPECT_EQ(section_volume3(m, c, volume3), SectionStatus::kDone);
  return volume3;
}

OrientedBox random_box(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> center(-0.8, 0.8), size(0.2, 2.0);
  std::normal_distribution<double> normal;
  return box_from_quaternion({center(rng), center(rng), center(rng)},
                             {size(rng), size(rng), size(rng)},
                             {normal(rng), normal(rng), normal(rng), normal(rng)});
}

TEST(BoxSectionVolume, AgreesWithTheSlabKernelOnRandomAndDegeneratePairs) {
  std::mt19937_64 rng(4242);
  std::uniform_int_distribution<int> quarters(-4, 4);
  std::uniform_real_distribution<double> exponent(8, 16);
  double worst = 0.0;
  for (int i = 0; i < 6000; ++i) {
    const OrientedBox a = random_box(rng);
    OrientedBox b = random_box(rng);
    if (i % 3 == 1) {  // B is A moved along A's axes by quarter sizes: shared planes
      b = a;
      for (int axis = 0; axis < 3; ++axis) {
        b.center += 0.25 * quarters(rng) * a.size[axis] * a.rotation.col(axis);
      }
      if (i % 2 == 1) b.size[i % 3] *= 0.5;
    } else if (i % 3 == 2) {  // B is A nudged by 1e-8..1e-16
      b = a;
      b.center += std::pow(10.0, -exponent(rng)) * Eigen::Vector3d(1.0, -0.5, 0.25);
    }
    double m[3][3], c[3];
    normalised_frame(a, b, m, c);
    double volume3 = -1.0;
    ASSERT_EQ(section_volume3(m, c, volume3), SectionStatus::kDone) << "pair " << i;
    const double reference = slab_volume3(m, c);
    worst = std::max(worst, std::abs(volume3 - reference));
    ASSERT_NEAR(volume3, reference, 1e-11) << "pair " << i;  // volumes of order 24
  }
  RecordProperty("max_abs_section_minus_slab", std::to_string(worst));
}

TEST(BoxSectionVolume, EarlyExitsOnKnownCases) {
  const Eigen::Vector4d q(0.9, 0.2, -0.3, 0.25);
  const OrientedBox a = box_from_quaternion({0.5, -1.0, 2.0}, {1.0, 2.0, 3.0}, q);
  // B inside A (a quarter-size copy at A's centre): 3 * vol(B) in A's frame = 24 / 64.
  OrientedBox inner = a;
  inner.size *= 0.25;
  EXPECT_NEAR(section_volume3_of(a, inner), 24.0 / 64.0, 1e-14);
  // A inside B: 3 * 8.
  OrientedBox outer = a;
  outer.size *= 4.0;
  EXPECT_NEAR(section_volume3_of(a, outer), 24.0, 1e-13);
  // Separated by one of A's planes.
  OrientedBox far = a;
  far.center += 1.01 * a.size.x() * a.rotation.col(0);
  EXPECT_EQ(section_volume3_of(a, far), 0.0);
  // Touching: a unit translation along A's axis makes the faces coplanar, opposite normals.
  OrientedBox touching = a;
  touching.center += a.size.y() * a.rotation.col(1);
  EXPECT_EQ(section_volume3_of(a, touching), 0.0);
  // Separated only by a plane of B: a slab rotated 45 deg about z off A's (1, 1) edge.
  const OrientedBox cube = box_from_yaw({0, 0, 0}, {2, 2, 2}, 0.0);
  const OrientedBox slab = box_from_rotation(
      {1.3, 1.3, 0.0}, {0.4, 2.0, 1.0},
      Eigen::AngleAxisd(kPi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  EXPECT_EQ(section_volume3_of(cube, slab), 0.0);
  // Nudging it 0.3 m towards the edge makes it cut A's corner edge region: the slab's near
  // face is then at distance 1.638 - 0.3 sqrt(2) < sqrt(2) from A's centre along (1,1,0).
  OrientedBox cutting = slab;
  cutting.center -= Eigen::Vector3d(0.3, 0.3, 0.0);
  double m[3][3], c[3];
  normalised_frame(cube, cutting, m, c);
  EXPECT_GT(section_volume3_of(cube, cutting), 0.0);
  EXPECT_NEAR(section_volume3_of(cube, cutting), slab_volume3(m, c), 1e-13);
}

}  // namespace
}  // namespace aos::geometry::internal
