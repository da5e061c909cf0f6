#pragma once
// Ground-truth views of the target: exact visibility (geometry::visible_fraction) from
// agent poses, and a search for a free pose that sees the target well. Used by the scene
// validity tests now and by the benchmark's difficulty labels and oracle later.

#include <memory>
#include <optional>
#include <vector>

#include "geometry/room.h"
#include "geometry/visibility.h"
#include "src/sim/agent.h"
#include "src/sim/scene.h"

namespace aos::sim {

/// The scene's triangles for ray casting (object id = instance id).
geometry::SceneMesh collision_mesh(const Scene& scene);

struct TargetViewOptions {
  int samples = 256;              ///< Surface samples on the target.
  double min_distance_m = 0.5;    ///< Candidate rings around the target...
  double max_distance_m = 3.5;
  double ring_step_m = 0.25;
  int angles = 24;                ///< ...and directions per ring.
};

/// Precomputed ray caster and target samples for one scene.
/// Turns `pose` (its x, z kept) to face `target`: yaw snapped to the agent's 45 deg steps,
/// the horizon that best centres the target vertically, `horizontal_distance` away.
void face_target(AgentPose& pose, const Eigen::Vector3d& target, double horizontal_distance,
                 const AgentOptions& agent = {});

class TargetViews {
 public:
  TargetViews(const Scene& scene, const geometry::PinholeCamera& camera, TargetViewOptions options = {},
              AgentOptions agent = {});

  const geometry::PinholeCamera& camera() const { return camera_; }
  const AgentOptions& agent() const { return agent_; }

  /// Visible fraction of the target from an agent pose.
  double visible_fraction(const AgentPose& pose) const;
  /// ... and from any camera pose (continuous pitch, e.g. an optimiser's viewpoint).
  double visible_fraction_from(const Eigen::Isometry3d& X_WC) const;

  struct Best {
    AgentPose pose;
    double fraction = 0.0;
  };
  /// The free pose (yaw a multiple of 45 deg facing the target, any horizon) with the
  /// largest visible fraction among the candidates; nullopt if no candidate is free.
  std::optional<Best> best_view(const geometry::FreeSpace& free_space) const;

  /// Every free candidate seeing at least `min_fraction` of the target, in candidate order
  /// (rings outwards, angles counter-clockwise).
  std::vector<Best> good_views(const geometry::FreeSpace& free_space, double min_fraction) const;

 private:
  TargetViews(const Scene& scene, const geometry::PinholeCamera& camera, TargetViewOptions options,
              AgentOptions agent, const geometry::SceneMesh& mesh);

  const Scene& scene_;
  geometry::PinholeCamera camera_;
  TargetViewOptions options_;
  AgentOptions agent_;
  geometry::RayCaster caster_;
  geometry::SurfaceSamples samples_;
};

}  // namespace aos::sim
