#include "src/sim/actuation_noise.h"

#include <algorithm>
#include <cmath>

namespace aos::sim {

namespace {
constexpr double kDegree = 3.14159265358979323846 / 180.0;

double standard_normal(Random& rng) {
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

bool is_move(Action a) {
  return a == Action::kMoveAhead || a == Action::kMoveBack || a == Action::kMoveLeft || a == Action::kMoveRight;
}
}  // namespace

double truncated_normal(Random& rng, double mean, double variance) {
  while (true) {
    const double z = standard_normal(rng);
    if (std::abs(z) <= 3.0) return mean + std::sqrt(variance) * z;
  }
}

MotionError draw_motion_error(Action action, double multiplier, double step_m, Random& rng) {
  MotionError e;
  if (multiplier == 0.0 || action == Action::kLookUp || action == Action::kLookDown) return e;
  const MotionNoiseModel& m = is_move(action) ? kLocobotMove : kLocobotTurn;
  e.along_m = multiplier * truncated_normal(rng, m.along_mean, m.along_variance);
  e.across_m = multiplier * truncated_normal(rng, m.across_mean, m.across_variance);
  e.yaw_rad = multiplier * truncated_normal(rng, m.yaw_mean, m.yaw_variance);
  if (is_move(action)) e.along_m = std::max(e.along_m, -0.95 * step_m);
  return e;
}

AgentPose commanded_pose(const AgentPose& pose, Action action, const AgentOptions& options) {
  AgentPose out = pose;
  const double yaw = pose.yaw_deg * kDegree;
  const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw)), right(-std::cos(yaw), std::sin(yaw));
  Eigen::Vector2d move = Eigen::Vector2d::Zero();
  double turn = 0.0;
  switch (action) {
    case Action::kMoveAhead: move = ahead; break;
    case Action::kMoveBack: move = -ahead; break;
    case Action::kMoveRight: move = right; break;
    case Action::kMoveLeft: move = -right; break;
    case Action::kRotateLeft: turn = options.rotate_deg; break;
    case Action::kRotateRight: turn = -options.rotate_deg; break;
    case Action::kLookUp: out.horizon_deg -= options.look_deg; return out;
    case Action::kLookDown: out.horizon_deg += options.look_deg; return out;
  }
  const Eigen::Vector2d to = Eigen::Vector2d(pose.x, pose.z) + options.step_m * move;
  out.x = to.x(), out.z = to.y();
  double w = std::fmod(pose.yaw_deg + turn, 360.0);
  if (w < 0) w += 360.0;
  out.yaw_deg = w == 360.0 ? 0.0 : w;
  return out;
}

ActionOutcome apply_noisy_action(const AgentPose& true_pose, Action action, const MotionError& error,
                                 const geometry::FreeSpace& free_space, const AgentOptions& options) {
  if (action == Action::kLookUp || action == Action::kLookDown) return apply_action(true_pose, action, free_space, options);
  ActionOutcome out;
  out.pose = true_pose;
  const double yaw = true_pose.yaw_deg * kDegree;
  const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw)), right(-std::cos(yaw), std::sin(yaw));
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();  // of the commanded motion
  double commanded_m = 0.0, turn_deg = 0.0;
  switch (action) {
    case Action::kMoveAhead: direction = ahead, commanded_m = options.step_m; break;
    case Action::kMoveBack: direction = -ahead, commanded_m = options.step_m; break;
    case Action::kMoveRight: direction = right, commanded_m = options.step_m; break;
    case Action::kMoveLeft: direction = -right, commanded_m = options.step_m; break;
    case Action::kRotateLeft: direction = ahead, turn_deg = options.rotate_deg; break;
    case Action::kRotateRight: direction = ahead, turn_deg = -options.rotate_deg; break;
    default: break;
  }
  // Across is to the left of the motion (a right-handed turn of +90 deg about +y).
  const Eigen::Vector2d left_of(direction.y(), -direction.x());
  const Eigen::Vector2d from(true_pose.x, true_pose.z);
  const Eigen::Vector2d to = from + (commanded_m + error.along_m) * direction + error.across_m * left_of;
  const bool free = free_space.is_move_free(from, to);
  if (commanded_m > 0.0 && !free) {
    out.success = false;
    out.collided = true;
    return out;
  }
  if (free) out.pose.x = to.x(), out.pose.z = to.y();
  // A turn over-turns by the yaw error; a move drifts by it.
  const double sign = turn_deg < 0.0 ? -1.0 : 1.0;
  double w = std::fmod(true_pose.yaw_deg + turn_deg + sign * error.yaw_rad / kDegree, 360.0);
  if (w < 0) w += 360.0;
  out.pose.yaw_deg = w == 360.0 ? 0.0 : w;
  return out;
}

}  // namespace aos::sim
