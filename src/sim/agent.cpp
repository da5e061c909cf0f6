#include "src/sim/agent.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "geometry/camera.h"
#include "src/common/error.h"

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

namespace {

std::vector<std::string_view> split_commas(std::string_view text) {
  std::vector<std::string_view> parts;
  size_t begin = 0;
  while (true) {
    const size_t comma = text.find(',', begin);
    parts.push_back(text.substr(begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin));
    if (comma == std::string_view::npos) return parts;
    begin = comma + 1;
  }
}

// A whole finite decimal number (leading/trailing blanks allowed), or nullopt.
std::optional<double> finite_number(std::string_view text) {
  const std::string s(text);
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0') return std::nullopt;
  return v;
}

}  // namespace

AgentPose with_zero_padding(const AgentPose& pose) {
  AgentPose out;
  std::memset(static_cast<void*>(&out), 0, sizeof out);
  out.x = pose.x, out.z = pose.z, out.yaw_deg = pose.yaw_deg, out.horizon_deg = pose.horizon_deg;
  return out;
}

AgentPose parse_pose_text(std::string_view text, const std::string& flag) {
  const auto parts = split_commas(text);
  std::string shown = "'";
  shown.append(text.substr(0, 200)).append(text.size() > 200 ? "...'" : "'");
  if (parts.size() != 4) throw InputError(flag + ": expected \"x,z,yaw_deg,horizon_deg\", got " + shown);
  std::optional<double> v[4];
  for (int i = 0; i < 4; ++i) {
    v[i] = finite_number(parts[static_cast<size_t>(i)]);
    if (!v[i]) throw InputError(flag + ": expected four finite numbers \"x,z,yaw_deg,horizon_deg\", got " + shown);
  }
  const double h = *v[3];
  if (h != std::round(h) || std::abs(h) > 360.0) {
    throw InputError(flag + ": horizon_deg must be a whole number of degrees, got " + shown);
  }
  return AgentPose{*v[0], *v[1], *v[2], static_cast<int>(h)};
}

std::vector<Action> parse_action_list(std::string_view text, const std::string& flag) {
  std::vector<Action> actions;
  if (text.empty()) return actions;
  for (const std::string_view name : split_commas(text)) {
    const auto a = action_from_name(name);
    if (!a) {
      throw InputError(flag + ": unknown action '" + std::string(name.substr(0, 60)) +
                       "' (MoveAhead, MoveBack, MoveLeft, MoveRight, RotateLeft, RotateRight, LookUp, LookDown)");
    }
    actions.push_back(*a);
  }
  return actions;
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
