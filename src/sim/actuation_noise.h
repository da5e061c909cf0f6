#pragma once
// World 2's optional actuation noise (docs/simulator.md, "World 2"): the LoCoBot ILQR
// model that habitat-sim ships in pyrobot_noisy_controls.py. A move or a turn lands off
// what was commanded by a translation (along and across the motion, metres) and a yaw
// (radians), each a normal deviate of the table's mean and variance truncated at 3 sigma,
// times the multiplier. Looks are exact.

#include "src/common/random.h"
#include "src/sim/agent.h"

namespace aos::sim {

struct MotionNoiseModel {
  double along_mean, across_mean, along_variance, across_variance;
  double yaw_mean, yaw_variance;
};
/// LoCoBot, ILQR controller: moves and turns.
inline constexpr MotionNoiseModel kLocobotMove{0.014, 0.009, 0.006, 0.005, 0.008, 0.004};
inline constexpr MotionNoiseModel kLocobotTurn{0.003, 0.003, 0.002, 0.003, 0.023, 0.012};

/// A normal deviate of this mean and variance, redrawn until within 3 standard deviations.
double truncated_normal(Random& rng, double mean, double variance);

struct MotionError {
  double along_m = 0.0, across_m = 0.0, yaw_rad = 0.0;
};

/// The error of one action: zero for looks, the move or turn model's draw times
/// `multiplier` otherwise (a move's along error no less than -0.95 of the step).
MotionError draw_motion_error(Action action, double multiplier, double step_m, Random& rng);

/// The pose an action asks for, unchecked (the agent's dead reckoning of a made action).
AgentPose commanded_pose(const AgentPose& pose, Action action, const AgentOptions& options = {});

/// The pose an action really reaches from `true_pose` (continuous yaw) when it lands off by
/// `error`; a translation that would leave the free space is not made (a turn still turns,
/// a move stays where it was and reports `collided`).
ActionOutcome apply_noisy_action(const AgentPose& true_pose, Action action, const MotionError& error,
                                 const geometry::FreeSpace& free_space, const AgentOptions& options = {});

}  // namespace aos::sim
