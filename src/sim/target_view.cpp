#include "src/sim/target_view.h"

#include <algorithm>
#include <cmath>

namespace aos::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

geometry::SceneMesh collision_mesh(const Scene& scene) {
  geometry::SceneMesh mesh;
  mesh.vertices.reserve(scene.mesh.positions.size());
  for (const auto& p : scene.mesh.positions) mesh.vertices.push_back(p.cast<double>());
  for (const RenderTriangle& t : scene.mesh.triangles) {
    mesh.triangles.emplace_back(t.v[0], t.v[1], t.v[2]);
    mesh.triangle_object.push_back(t.instance);
  }
  return mesh;
}

TargetViews::TargetViews(const Scene& scene, const geometry::PinholeCamera& camera, TargetViewOptions options,
                         AgentOptions agent)
    : TargetViews(scene, camera, options, agent, collision_mesh(scene)) {}

// The collision mesh is built once and serves both the ray caster (the target's
// occluders: visibility by segment queries) and the samples.
TargetViews::TargetViews(const Scene& scene, const geometry::PinholeCamera& camera, TargetViewOptions options,
                         AgentOptions agent, const geometry::SceneMesh& mesh)
    : scene_(scene), camera_(camera), options_(options), agent_(agent),
      caster_(mesh, geometry::RayCasterOptions{.exclude_object = scene.target_instance}),
      samples_(geometry::sample_surface(mesh, scene.target_instance, options.samples, scene.spec.seed + 1)) {}

double TargetViews::visible_fraction(const AgentPose& pose) const {
  return visible_fraction_from(camera_pose_of(pose, agent_));
}

double TargetViews::visible_fraction_from(const Eigen::Isometry3d& X_WC) const {
  return geometry::visible_fraction(caster_, samples_, scene_.target_instance, X_WC, camera_);
}

void face_target(AgentPose& pose, const Eigen::Vector3d& target, double horizontal_distance, const AgentOptions& agent) {
  // Snapped to the 45-degree yaws the agent can reach.
  const double yaw = std::atan2(target.x() - pose.x, target.z() - pose.z) * 180.0 / kPi;
  pose.yaw_deg = std::fmod(std::round(yaw / 45.0) * 45.0 + 360.0, 360.0);
  const double pitch = std::atan2(agent.camera_height_m - target.y(), horizontal_distance) * 180.0 / kPi;
  pose.horizon_deg = static_cast<int>(std::clamp(std::round(pitch / 30.0) * 30.0, -30.0, 60.0));
}

std::optional<TargetViews::Best> TargetViews::best_view(const geometry::FreeSpace& free_space) const {
  std::optional<Best> best;
  for (const Best& b : good_views(free_space, -1.0)) {
    if (!best || b.fraction > best->fraction) best = b;
  }
  return best;
}

std::vector<TargetViews::Best> TargetViews::good_views(const geometry::FreeSpace& free_space,
                                                       double min_fraction) const {
  const SceneObject& target = scene_.object(scene_.target_instance);
  const Eigen::Vector3d c = target.box.center;
  std::vector<Best> views;
  for (double r = options_.min_distance_m; r <= options_.max_distance_m + 1e-9; r += options_.ring_step_m) {
    for (int k = 0; k < options_.angles; ++k) {
      const double a = 2 * kPi * k / options_.angles;
      AgentPose pose;
      pose.x = c.x() + r * std::sin(a);
      pose.z = c.z() + r * std::cos(a);
      if (!free_space.is_free({pose.x, pose.z})) continue;
      face_target(pose, c, r, agent_);
      const double f = visible_fraction(pose);
      if (f >= min_fraction) views.push_back(Best{pose, f});
    }
  }
  return views;
}

}  // namespace aos::sim
