#pragma once
// The frontier-exploration baseline (`aos_eval --method frontier`, docs/baselines.md): no
// learning in the policy. From depth and the agent's own pose it keeps a top-down
// occupancy map (unknown / free / occupied); it walks, by breadth-first search over the
// agent's own actions on that map, to the nearest pose that faces unknown space (a
// frontier, Yamauchi 1997); once the learned detector reports the target it walks to a
// pose at a viewing distance from the reported box, facing it, with the horizon that
// centres it, and leaves the stop to the learned controller (Algorithm 1). Agent-side
// only: depth, intrinsics, the agent's pose and the detector's output; no ground truth.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "src/benchmark/runner.h"
#include "src/common/random.h"
#include "src/detect/detector.h"

namespace aos::plan {

struct FrontierOptions {
  double cell_m = 0.1;             ///< Map resolution.
  int map_cells = 256;             ///< The map is map_cells^2, centred on the start (25.6 m).
  int pixel_stride = 4;            ///< Depth pixels used: every stride-th in u and v.
  double floor_m = 0.05;           ///< Points below this height are floor (free).
  double obstacle_top_m = 1.8;     ///< Points between floor_m and this are obstacles.
  double body_margin_m = 0.0;      ///< Added to the agent's radius (0.2 m) for planning.
  double frontier_view_m = 2.0;    ///< A pose faces a frontier: unknown cells within this, ahead.
  int max_expansions = 6000;       ///< Search budget per step (poses).
  /// The detector "reports" the target: a detection with at least this controller
  /// confidence (the stop itself is the controller's 0.25, in the runner).
  float report_confidence = 0.15f;
  double view_min_m = 1.0;         ///< Approach: stand this far from the box's centre...
  double view_max_m = 2.0;         ///< ...at most this far,
  /// and after this many steps at such a pose without the controller stopping, the report
  /// is dropped (its place remembered) and exploration resumes.
  int patience_steps = 3;
};

class FrontierPolicy final : public benchmark::Policy {
 public:
  /// Shares the frame analysis with the runner's learned detector (made with the same
  /// object by make_learned_detector_and_stop): each frame is analysed once.
  FrontierPolicy(std::shared_ptr<detect::ObjectDetector> detector, FrontierOptions options = {});

  std::string name() const override { return "frontier"; }
  void begin_episode(const std::string& sample_id, std::uint64_t seed) override;
  sim::Action act(const sim::Observation& o, sim::Category target, int t) override;

  // For tests and figures: the map (row-major, map_cells^2), cell states below.
  enum Cell : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };
  const std::vector<std::uint8_t>& map() const { return map_; }
  Eigen::Vector2i cell_of(double x, double z) const;
  Eigen::Vector2d cell_centre(const Eigen::Vector2i& cell) const {
    return origin_ + (cell.cast<double>() + Eigen::Vector2d::Constant(0.5)) * options_.cell_m;
  }
  /// The approach target (the reported box's centre), if any.
  const std::optional<Eigen::Vector3d>& goal() const { return goal_; }

 private:
  struct Pose {
    double x, z;
    int yaw;  // multiples of 45 deg, 0..7
  };
  sim::Action choose(const sim::Observation& o, sim::Category target, int t);
  void integrate(const sim::Observation& o);
  void remember_refusal(const sim::Observation& o);
  void mark_ray(const Eigen::Vector2i& from, const Eigen::Vector2i& to, bool end_occupied);
  bool body_free(double x, double z) const;
  bool faces_frontier(const Pose& p) const;
  bool views_goal(const Pose& p) const;
  /// The first action of a shortest action sequence to a pose where `goal_test` holds, or
  /// nullopt when none is within the budget.
  template <class GoalTest>
  std::optional<sim::Action> first_step_to(const Pose& start, GoalTest goal_test);
  std::uint8_t at(const Eigen::Vector2i& c) const;

  std::shared_ptr<detect::ObjectDetector> detector_;
  FrontierOptions options_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // world (x, z) of cell (0, 0)'s corner
  std::vector<std::uint8_t> map_;
  std::optional<Eigen::Vector3d> goal_;
  std::vector<Eigen::Vector3d> dropped_;  // reports given up on
  int steps_at_goal_ = 0;
  Random rng_{0};
  // The last action and the pose it was taken from: a move that left the pose unchanged
  // was refused (the agent's bump sensor), and its destination is marked occupied.
  std::optional<sim::Action> last_action_;
  sim::AgentPose last_pose_;
  // The search's reused buffers: a visit stamp per (cell, yaw), the queue, parents.
  struct Node {
    Pose pose;
    int parent;
    sim::Action first;
  };
  std::vector<std::uint32_t> stamp_;
  std::uint32_t generation_ = 0;
  std::vector<Node> nodes_;
};

}  // namespace aos::plan
