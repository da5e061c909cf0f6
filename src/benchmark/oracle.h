#pragma once
// The oracle searcher (docs/benchmark.md, "Oracle"): the shortest action sequence from a
// start pose to a pose that sees the target well.
//
// A goal pose is within `viewpoint_tolerance_m` of one of the given viewpoints (the
// optimiser's, or any caller's), at a horizontal range in [min_range_m, max_range_m] from
// the target's centre, and sees at least `min_visible_fraction` of the target (exact
// visibility). The search is A* over poses reached with the eight actions (collisions and
// failed looks are not edges), with the heuristic ceil((d - tolerance) / 0.25), d the
// distance to the nearest viewpoint: every move changes the position by exactly 0.25 m and
// rotations and looks do not move, so the heuristic never overestimates and is consistent,
// and A* returns a shortest sequence. Positions are continuous (45-degree moves leave any
// grid), so two poses whose positions agree to `merge_m` (1 mm) with the same yaw and
// horizon are one state; the result is shortest in that merged graph.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/room.h"
#include "src/sim/agent.h"
#include "src/sim/target_view.h"

namespace aos::benchmark {

struct OracleOptions {
  double min_visible_fraction = 0.4;   ///< Of the target's camera-facing surface.
  double min_range_m = 0.5;            ///< Horizontal camera-to-target-centre range.
  double max_range_m = 2.5;
  double viewpoint_tolerance_m = 0.5;  ///< Distance to the nearest viewpoint.
  int max_length = 60;                 ///< Longest sequence searched.
  int max_expansions = 400000;         ///< Work bound.
  double merge_m = 1e-3;               ///< Positions closer than this are one state.
};

enum class OracleStatus {
  kFound,           ///< A shortest sequence (possibly empty: the start is a goal).
  kNoPath,          ///< Every state within max_length was searched: no goal reachable.
  kExpansionLimit,  ///< Stopped after max_expansions.
};

const char* oracle_status_name(OracleStatus s);

struct OracleResult {
  OracleStatus status = OracleStatus::kNoPath;
  std::vector<sim::Action> actions;
  sim::AgentPose final_pose;
  double final_visible_fraction = 0.0;
  int expansions = 0;
  int visibility_queries = 0;
};

/// The goal test on its own (for checks and replays).
bool is_goal(const sim::AgentPose& pose, double visible_fraction, const Eigen::Vector3d& target_center,
             const std::vector<Eigen::Vector2d>& viewpoints, const OracleOptions& options);

/// Searches from `start`. `heuristic` false gives plain breadth-first search (for tests).
OracleResult find_shortest_view(const sim::AgentPose& start, const geometry::FreeSpace& free_space,
                                const sim::TargetViews& views, const Eigen::Vector3d& target_center,
                                const std::vector<Eigen::Vector2d>& viewpoints, const OracleOptions& options = {},
                                const sim::AgentOptions& agent = {}, bool heuristic = true);

}  // namespace aos::benchmark
