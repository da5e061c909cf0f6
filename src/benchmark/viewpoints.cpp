#include "src/benchmark/viewpoints.h"

#include <algorithm>
#include <cmath>

#include "geometry/camera.h"

namespace aos::benchmark {

solvers::ViewpointProblem viewpoint_problem(const sim::Scene& scene, const sim::AgentOptions& agent,
                                            const geometry::PinholeCamera& camera, double min_range_m,
                                            double max_range_m) {
  const sim::SceneObject& target = scene.object(scene.target_instance);
  solvers::ViewpointProblem p;
  p.target_center = target.box.center;
  p.target_radius_m = 0.5 * target.box.size.norm();
  p.target_yaw_rad = target.yaw_rad;
  p.floor_rects = scene.floor_rects;
  p.camera_height_m = agent.camera_height_m;
  p.agent_radius_m = agent.body.radius_m;
  p.tan_half_hfov = camera.tan_half_hfov();
  p.tan_half_vfov = camera.tan_half_vfov();
  p.min_range_m = min_range_m;
  p.max_range_m = max_range_m;
  p.preferred_range_m = 0.5 * (min_range_m + max_range_m);
  // Only what can matter: footprints the agent's disc could touch within the maximum
  // range, and parts that could cut a sight line. The line runs from the camera down (or
  // up) to the target, so it never goes below the lower of the two ends: parts entirely
  // below that cannot hide the target.
  const Eigen::Vector2d t(target.box.center.x(), target.box.center.z());
  const double disc_reach = max_range_m + agent.body.radius_m + 0.05;
  for (const auto& o : scene.room.obstacles) {
    const bool blocks = o.max_y > agent.body.step_height_m && o.min_y < agent.body.height_m;
    if (!blocks || o.object_id == scene.target_instance) continue;
    double nearest = HUGE_VAL;
    for (size_t i = 0; i < o.footprint.size(); ++i) {
      const Eigen::Vector2d a = o.footprint[i], b = o.footprint[(i + 1) % o.footprint.size()];
      const double u = std::clamp((t - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-12), 0.0, 1.0);
      nearest = std::min(nearest, (a + u * (b - a) - t).norm());
    }
    if (nearest < disc_reach) p.obstacles.push_back(o.footprint);
  }
  const double lowest_line = std::min(agent.camera_height_m, target.box.center.y() - p.target_radius_m);
  for (const sim::SceneObject& object : scene.objects) {
    if (object.category <= sim::Category::kWindow || object.category == sim::Category::kRug ||
        object.instance_id == scene.target_instance) {
      continue;
    }
    for (const auto& part : object.parts) {
      const double half_diagonal = 0.5 * part.size.norm();
      if (part.center.y() + half_diagonal < lowest_line) continue;
      if ((Eigen::Vector2d(part.center.x(), part.center.z()) - t).norm() > max_range_m + half_diagonal) continue;
      p.occluders.push_back(part);
    }
  }
  return p;
}

ViewpointSearch search_viewpoints(const sim::Scene& scene, const geometry::FreeSpace& free_space,
                                  const sim::TargetViews& views, double min_visible_fraction, double min_range_m,
                                  double max_range_m, const solvers::ViewpointOptions& options,
                                  const std::vector<sim::TargetViews::Best>& candidates) {
  ViewpointSearch search;
  const solvers::ViewpointProblem problem =
      viewpoint_problem(scene, views.agent(), views.camera(), min_range_m, max_range_m);
  if (candidates.empty()) {
    search.summary = solvers::optimize_viewpoints(problem, options);
  } else {
    std::vector<sim::TargetViews::Best> sorted = candidates;
    std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.fraction > b.fraction; });
    std::vector<std::array<double, 4>> starts;
    for (const auto& c : sorted) {
      bool distinct = true;
      for (const auto& s : starts) distinct = distinct && std::hypot(s[0] - c.pose.x, s[1] - c.pose.z) >= 0.5;
      if (!distinct) continue;
      const double degree = 3.14159265358979323846 / 180.0;
      starts.push_back({c.pose.x, c.pose.z, c.pose.yaw_deg * degree, c.pose.horizon_deg * degree});
      if (static_cast<int>(starts.size()) >= options.starts) break;
    }
    search.summary = solvers::optimize_viewpoints_from(problem, options, starts);
  }
  for (const solvers::Viewpoint& v : search.summary.solutions) {
    CheckedViewpoint c;
    c.solution = v;
    c.free = free_space.is_free({v.x, v.z});
    c.visible_fraction = views.visible_fraction_from(
        geometry::camera_pose({v.x, problem.camera_height_m, v.z}, v.yaw_rad, v.pitch_rad));
    search.checked.push_back(c);
    // Converged, or stopped at the iteration limit at a feasible point: either way the
    // exact checks decide.
    const bool usable = v.status == solvers::ViewpointStatus::kOptimal ||
                        (v.status == solvers::ViewpointStatus::kIterationLimit && v.max_violation <= 1e-6);
    if (usable && c.free && c.visible_fraction >= min_visible_fraction) {
      search.accepted.push_back(c);
    }
  }
  return search;
}

}  // namespace aos::benchmark
