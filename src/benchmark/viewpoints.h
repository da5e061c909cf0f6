#pragma once
// The optimiser's viewpoints for a scene's target, each checked with exact geometry
// (docs/benchmark.md, "Viewpoint optimiser").

#include <vector>

#include "solvers/viewpoint_optimizer.h"
#include "src/sim/scene.h"
#include "src/sim/target_view.h"

namespace aos::benchmark {

/// The NLP data of a scene: floor pieces, blocking footprints, occluders within reach.
solvers::ViewpointProblem viewpoint_problem(const sim::Scene& scene, const sim::AgentOptions& agent,
                                            const geometry::PinholeCamera& camera, double min_range_m,
                                            double max_range_m);

struct CheckedViewpoint {
  solvers::Viewpoint solution;
  bool free = false;              ///< Exact free-space check of the disc.
  double visible_fraction = 0.0;  ///< Exact visibility from the continuous pose.
};

/// Solves, then checks every solution exactly; `accepted` holds those that converged
/// (optimal) or stopped at the iteration limit at a feasible point (largest violation
/// <= 1e-6), whose disc is free and that see at least `min_visible_fraction` of the
/// target.
struct ViewpointSearch {
  solvers::ViewpointSummary summary;
  std::vector<CheckedViewpoint> checked;
  std::vector<CheckedViewpoint> accepted;
};
/// Starts: `options.starts` points on a ring, or, when `candidates` is not empty, the
/// best of them (largest visible fraction first, at least 0.5 m apart).
ViewpointSearch search_viewpoints(const sim::Scene& scene, const geometry::FreeSpace& free_space,
                                  const sim::TargetViews& views, double min_visible_fraction, double min_range_m,
                                  double max_range_m, const solvers::ViewpointOptions& options = {},
                                  const std::vector<sim::TargetViews::Best>& candidates = {});

}  // namespace aos::benchmark
