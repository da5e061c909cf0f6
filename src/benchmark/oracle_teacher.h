#pragma once
// The imitation expert (docs/planner.md, "Pretraining"): the A* oracle walking to the
// Ipopt viewpoints of a benchmark sample's scene, asked for its next action from any pose.
// It reads ground truth (it is the teacher); the student sees only observations.

#include <memory>
#include <optional>
#include <vector>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"

namespace aos::benchmark {

class OracleTeacher {
 public:
  /// Rebuilds the sample's scene, exact target views and goal set (the optimiser runs
  /// again: about 0.1 s). `max_length` bounds the searched sequences.
  OracleTeacher(const BenchmarkConfig& config, const Sample& sample, int max_length = 60);
  ~OracleTeacher();

  /// The first action of a shortest sequence from `pose` to a good view; nullopt when
  /// `pose` is already a goal or no goal is reachable within max_length.
  std::optional<sim::Action> next_action(const sim::AgentPose& pose) const;
  /// The whole shortest sequence (empty at a goal); nullopt when unreachable.
  std::optional<std::vector<sim::Action>> shortest(const sim::AgentPose& pose) const;

 private:
  struct World;
  std::unique_ptr<World> world_;
  OracleOptions options_;
};

}  // namespace aos::benchmark
