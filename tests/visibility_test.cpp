// Ray casting, camera poses and ground-truth visibility on hand-built scenes.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "geometry/visibility.h"
#include "src/common/error.h"

namespace aos::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTarget = 7;

// Camera 1.5 m up at the origin looking along +z; target cube 0.5 m, 3 m ahead.
struct Scene {
  SceneMesh mesh;
  Eigen::Isometry3d X_WC = camera_pose({0, 1.5, 0}, 0.0, 0.0);
  PinholeCamera camera;
  Scene() { append_box(mesh, box_from_yaw({0, 1.5, 3}, {0.5, 0.5, 0.5}, 0.3), kTarget); }
  // Both ways of answering (first hits skipping the target, segment queries on the
  // target's occluders) must agree sample for sample.
  double fraction() const {
    const SurfaceSamples samples = sample_surface(mesh, kTarget, 2000, 5);
    const double by_first_hit = visible_fraction(RayCaster(mesh), samples, kTarget, X_WC, camera);
    const RayCaster occluders(mesh, RayCasterOptions{.exclude_object = kTarget});
    EXPECT_EQ(visible_fraction(occluders, samples, kTarget, X_WC, camera), by_first_hit);
    return by_first_hit;
  }
};

TEST(CameraPose, AxesFollowYawAndHorizon) {
  const Eigen::Isometry3d ahead = camera_pose({1, 2, 3}, 0.0, 0.0);
  EXPECT_TRUE(ahead.linear().col(2).isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(ahead.linear().col(1).isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_NEAR(ahead.linear().determinant(), 1.0, 1e-12);
  const Eigen::Isometry3d right = camera_pose({0, 0, 0}, kPi / 2, 0.0);
  EXPECT_TRUE(right.linear().col(2).isApprox(Eigen::Vector3d(1, 0, 0)));
  const Eigen::Isometry3d down = camera_pose({0, 0, 0}, 0.0, kPi / 6);  // horizon 30 deg
  EXPECT_NEAR(down.linear().col(2).y(), -0.5, 1e-12);
  EXPECT_NEAR(down.linear().col(2).z(), std::sqrt(3.0) / 2, 1e-12);
}

TEST(PinholeCamera, FieldOfViewAndFocalLength) {
  PinholeCamera camera;
  EXPECT_NEAR(camera.focal_px(), 150.0, 1e-12);  // 300 px, 90 deg
  EXPECT_TRUE(camera.in_view({0.99, 0, 1}));
  EXPECT_FALSE(camera.in_view({1.01, 0, 1}));
  EXPECT_FALSE(camera.in_view({0, 0, -1}));
  camera.height = 150;
  EXPECT_TRUE(camera.in_view({0, 0.49, 1}));
  EXPECT_FALSE(camera.in_view({0, 0.51, 1}));
}

TEST(RayCaster, FirstHitDistanceAndObject) {
  SceneMesh mesh;
  append_box(mesh, box_from_yaw({0, 0, 5}, {2, 2, 2}, 0.0), 1);   // front face at z = 4
  append_box(mesh, box_from_yaw({0, 0, 10}, {2, 2, 2}, 0.0), 2);  // behind it
  const RayCaster caster(mesh);
  EXPECT_EQ(caster.triangle_count(), 24);
  const auto hit = caster.first_hit({0.1, 0.2, 0}, {0, 0, 2});  // non-unit direction
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 4.0, 1e-12);
  EXPECT_EQ(hit->object_id, 1);
  const auto skipped = caster.first_hit({0.1, 0.2, 0}, {0, 0, 1}, 1);
  ASSERT_TRUE(skipped.has_value());
  EXPECT_NEAR(skipped->distance, 9.0, 1e-12);
  EXPECT_EQ(skipped->object_id, 2);
  EXPECT_FALSE(caster.first_hit({0, 0, 0}, {0, 0, -1}).has_value());
}

TEST(RayCaster, ExcludedObjectAndSegmentQueries) {
  SceneMesh mesh;
  append_box(mesh, box_from_yaw({0, 0, 5}, {2, 2, 2}, 0.0), 1);   // faces at z = 4, 6
  append_box(mesh, box_from_yaw({0, 0, 10}, {2, 2, 2}, 0.0), 2);  // faces at z = 9, 11
  const RayCaster without_1(mesh, RayCasterOptions{.exclude_object = 1});
  EXPECT_EQ(without_1.triangle_count(), 12);
  EXPECT_EQ(without_1.excluded_object(), 1);
  const auto hit = without_1.first_hit({0.1, 0.2, 0}, {0, 0, 1});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 9.0, 1e-12);
  EXPECT_EQ(hit->object_id, 2);
  EXPECT_GE(hit->triangle, 12);  // an index into the mesh, whose first 12 are object 1's
  EXPECT_EQ(mesh.triangle_object[hit->triangle], 2);
  EXPECT_TRUE(without_1.segment_blocked({0.1, 0.2, 0}, {0.1, 0.2, 9.5}));
  EXPECT_FALSE(without_1.segment_blocked({0.1, 0.2, 0}, {0.1, 0.2, 8.9}));  // box 1 left out
  EXPECT_FALSE(without_1.segment_blocked({3, 0, 0}, {3, 0, 20}));            // beside both
  const RayCaster all(mesh);
  EXPECT_EQ(all.excluded_object(), -1);
  EXPECT_TRUE(all.segment_blocked({0.1, 0.2, 0}, {0.1, 0.2, 4.5}));
}

TEST(Visibility, OccluderTreeAgreesWithFirstHitsInAClutteredRoom) {
  SceneMesh mesh;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> x(0.5, 5.5), y(0.1, 2.0), size(0.1, 1.0), yaw(-3, 3);
  for (int i = 0; i < 60; ++i) {
    append_box(mesh, box_from_yaw({x(rng), y(rng), x(rng)}, {size(rng), size(rng), size(rng)},
                                  yaw(rng)), i);
  }
  constexpr int kObject = 10;
  const SurfaceSamples samples = sample_surface(mesh, kObject, 256, 3);
  const RayCaster all(mesh);
  const RayCaster occluders(mesh, RayCasterOptions{.exclude_object = kObject});
  int partly_visible = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d eye(x(rng), 1.5, x(rng));
    const Eigen::Vector3d to_target = samples.points[0] - eye;
    const Eigen::Isometry3d X_WC =
        camera_pose(eye, std::atan2(to_target.x(), to_target.z()), 0.3);
    const double expected = visible_fraction(all, samples, kObject, X_WC, PinholeCamera{});
    ASSERT_EQ(visible_fraction(occluders, samples, kObject, X_WC, PinholeCamera{}), expected)
        << "pose " << i;
    if (expected > 0.0 && expected < 1.0) ++partly_visible;
  }
  EXPECT_GT(partly_visible, 20);  // the poses really exercise occlusion
}

TEST(SceneMesh, BoxTrianglesAreWoundOutwards) {
  SceneMesh mesh;
  const OrientedBox box = box_from_quaternion({1, 2, 3}, {0.3, 0.5, 0.7}, {0.9, 0.1, 0.3, -0.2});
  append_box(mesh, box, 0);
  double area = 0.0;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d centroid =
        (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
    EXPECT_GT(mesh.normal(t).dot(centroid - box.center), 0.0) << "triangle " << t;
    area += mesh.area(t);
  }
  EXPECT_NEAR(area, 2 * (0.3 * 0.5 + 0.5 * 0.7 + 0.3 * 0.7), 1e-12);
}

TEST(Visibility, UnobstructedCentredTargetIsFullyVisible) {
  EXPECT_DOUBLE_EQ(Scene().fraction(), 1.0);
}

TEST(Visibility, WallBetweenCameraAndTargetGivesZero) {
  Scene scene;
  append_box(scene.mesh, box_from_yaw({0, 1.5, 1.5}, {4, 3, 0.1}, 0.0), 1);
  EXPECT_DOUBLE_EQ(scene.fraction(), 0.0);
}

TEST(Visibility, HalfHiddenTargetGivesAboutHalf) {
  Scene scene;
  scene.mesh = SceneMesh();
  append_box(scene.mesh, box_from_yaw({0, 1.5, 3}, {0.5, 0.5, 0.5}, 0.0), kTarget);
  // An occluder at z = 2 covering x < 0 hides the half of the target left of the axis.
  append_box(scene.mesh, box_from_yaw({-1.0, 1.5, 2.0}, {2.0, 2.0, 0.05}, 0.0), 1);
  EXPECT_NEAR(scene.fraction(), 0.5, 0.05);
}

TEST(Visibility, TargetBehindOrBesideTheCameraIsNotVisible) {
  Scene behind;
  behind.X_WC = camera_pose({0, 1.5, 0}, kPi, 0.0);
  EXPECT_DOUBLE_EQ(behind.fraction(), 0.0);
  Scene half_out;  // the camera turned so the target straddles the right image border
  half_out.mesh = SceneMesh();
  append_box(half_out.mesh, box_from_yaw({0, 1.5, 3}, {0.5, 0.5, 0.01}, 0.0), kTarget);
  half_out.X_WC = camera_pose({0, 1.5, 0}, -kPi / 4, 0.0);  // border ray passes the centre
  EXPECT_NEAR(half_out.fraction(), 0.5, 0.05);
}

TEST(Visibility, SamplesAreDeterministicAndOnTheSurface) {
  Scene scene;
  const SurfaceSamples a = sample_surface(scene.mesh, kTarget, 100, 9);
  const SurfaceSamples b = sample_surface(scene.mesh, kTarget, 100, 9);
  ASSERT_EQ(a.points.size(), 100u);
  for (size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i], b.points[i]);
    const Eigen::Vector3d local =
        yaw_rotation(0.3).transpose() * (a.points[i] - Eigen::Vector3d(0, 1.5, 3));
    EXPECT_NEAR(local.cwiseAbs().maxCoeff(), 0.25, 1e-12);  // on a face of the cube
  }
  EXPECT_THROW(sample_surface(scene.mesh, 99, 10), InputError);
  EXPECT_THROW(sample_surface(scene.mesh, kTarget, 0), InputError);
}

}  // namespace
}  // namespace aos::geometry
