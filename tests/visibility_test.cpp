// Ray casting, camera poses and ground-truth visibility on hand-built scenes.
#include <cmath>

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
  double fraction() const {
    const RayCaster caster(mesh);
    return visible_fraction(caster, sample_surface(mesh, kTarget, 2000, 5), kTarget, X_WC,
                            camera);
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
