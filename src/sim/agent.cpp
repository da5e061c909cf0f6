#include "src/sim/agent.h"

#include <array>
#include <cmath>

#include "geometry/camera.h"

namespace aos::sim {

namespace {
constexpr double kDegree = 3.14159265358979323846 / 180.0;
constexpr std::array<std::string_view, kActionCount> kNames = {
    "MoveAhead", "MoveBack", "MoveLeft", "MoveRight", "RotateLeft", "RotateRight", "LookUp", "LookDown"};

double wrap_degrees(double yaw) {
  double w = std::fmod(yaw, 360.0);
  if (w < 0) w += 360.0;
  return w == 360.0 ? 0.0 : w;
}
}  // namespace

std::string_view action_name(Action a) { return kNames[static_cast<int>(a)]; }

std::optional<Action> action_from_name(std::string_view name) {
  for (int i = 0; i < kActionCount; ++i) {
    if (kNames[i] == name) return static_cast<Action>(i);
  }
  return std::nullopt;
}

ActionOutcome apply_action(const AgentPose& pose, Action action, const geometry::FreeSpace& free_space,
                           const AgentOptions& options) {
  ActionOutcome out;
  out.pose = pose;
  const double yaw = pose.yaw_deg * kDegree;
  const Eigen::Vector2d ahead(std::sin(yaw), std::cos(yaw));
  const Eigen::Vector2d right(-std::cos(yaw), std::sin(yaw));
  Eigen::Vector2d move = Eigen::Vector2d::Zero();
  switch (action) {
    case Action::kMoveAhead: move = ahead; break;
    case Action::kMoveBack: move = -ahead; break;
    case Action::kMoveRight: move = right; break;
    case Action::kMoveLeft: move = -right; break;
    case Action::kRotateLeft: out.pose.yaw_deg = wrap_degrees(pose.yaw_deg + options.rotate_deg); return out;
    case Action::kRotateRight: out.pose.yaw_deg = wrap_degrees(pose.yaw_deg - options.rotate_deg); return out;
    case Action::kLookUp:
    case Action::kLookDown: {
      const int h = pose.horizon_deg + (action == Action::kLookDown ? options.look_deg : -options.look_deg);
      if (h < options.min_horizon_deg || h > options.max_horizon_deg) {
        out.success = false;
        out.failed = true;
      } else {
        out.pose.horizon_deg = h;
      }
      return out;
    }
  }
  const Eigen::Vector2d from(pose.x, pose.z);
  const Eigen::Vector2d to = from + options.step_m * move;
  if (!free_space.is_move_free(from, to)) {
    out.success = false;
    out.collided = true;
    return out;
  }
  out.pose.x = to.x();
  out.pose.z = to.y();
  return out;
}

Eigen::Isometry3d camera_pose_of(const AgentPose& pose, const AgentOptions& options) {
  return geometry::camera_pose({pose.x, options.camera_height_m, pose.z}, pose.yaw_deg * kDegree,
                               pose.horizon_deg * kDegree);
}

}  // namespace aos::sim
