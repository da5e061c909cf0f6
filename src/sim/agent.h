#pragma once
// The agent's pose and its eight actions, exactly as the paper (AI2-THOR defaults).
//
// Pose: position (x, z) on the floor, yaw in degrees (the camera looks along
// (sin yaw, 0, cos yaw); RotateLeft adds 45, RotateRight subtracts 45, as R_y(yaw) turns
// +z towards +x), horizon in degrees (camera pitch, positive looks down; one of -30, 0,
// 30, 60). Moves are 0.25 m in the agent's frame: ahead = (sin yaw, cos yaw), right =
// (-cos yaw, sin yaw) (the camera's +x axis).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/room.h"

namespace aos::sim {

enum class Action : std::uint8_t {
  kMoveAhead, kMoveBack, kMoveLeft, kMoveRight, kRotateLeft, kRotateRight, kLookUp, kLookDown,
};
inline constexpr int kActionCount = 8;

std::string_view action_name(Action a);  ///< "MoveAhead", ...
std::optional<Action> action_from_name(std::string_view name);

struct AgentPose {
  double x = 0.0, z = 0.0;  ///< Metres.
  double yaw_deg = 0.0;     ///< In [0, 360).
  int horizon_deg = 0;      ///< -30, 0, 30 or 60.
};

/// The pose with its 4 padding bytes (after horizon_deg) zeroed, for byte encodings of it
/// (the checkpoints' environments): copied as they are, those bytes carry whatever the
/// stack held, and two identical runs would write different checkpoint bytes.
AgentPose with_zero_padding(const AgentPose& pose);

/// The text forms of aos_sim's flags (docs/formats.md): a pose "x,z,yaw_deg,horizon_deg"
/// (finite numbers, an integer horizon) and a comma-separated action list (may be empty).
/// `flag` names the source in the message. @throws InputError "FLAG: problem".
AgentPose parse_pose_text(std::string_view text, const std::string& flag);
std::vector<Action> parse_action_list(std::string_view text, const std::string& flag);

struct AgentOptions {
  double step_m = 0.25;            ///< MoveAhead/Back/Left/Right.
  double rotate_deg = 45.0;        ///< RotateLeft/Right.
  int look_deg = 30;               ///< LookUp/Down.
  int min_horizon_deg = -30;       ///< Looking up at most 30 deg.
  int max_horizon_deg = 60;        ///< Looking down at most 60 deg.
  double camera_height_m = 1.575;  ///< Above the floor, fixed.
  geometry::AgentBody body;        ///< Radius 0.2 m.
};

struct ActionOutcome {
  AgentPose pose;         ///< The pose after the action (unchanged if it did not succeed).
  bool success = true;    ///< AI2-THOR's lastActionSuccess.
  bool collided = false;  ///< A move that would leave the free space.
  bool failed = false;    ///< A look past the horizon limits.
};

/// Applies one action; moves are checked with the exact swept-disc query.
ActionOutcome apply_action(const AgentPose& pose, Action action, const geometry::FreeSpace& free_space,
                           const AgentOptions& options = {});

/// X_WC of the agent's camera.
Eigen::Isometry3d camera_pose_of(const AgentPose& pose, const AgentOptions& options = {});

}  // namespace aos::sim
