#include "src/benchmark/oracle.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include "src/common/error.h"

namespace aos::benchmark {

namespace {

struct Node {
  sim::AgentPose pose;
  int g = 0;
  int parent = -1;
  sim::Action action = sim::Action::kMoveAhead;  // the action that reached this node
};

std::uint64_t state_key(const sim::AgentPose& p, double merge_m) {
  const auto qx = static_cast<std::int64_t>(std::llround(p.x / merge_m));
  const auto qz = static_cast<std::int64_t>(std::llround(p.z / merge_m));
  const auto yaw = static_cast<std::int64_t>(std::llround(p.yaw_deg * 8.0)) % (360 * 8);
  const auto horizon = static_cast<std::int64_t>(p.horizon_deg + 90);
  std::uint64_t h = 14695981039346656037ULL;
  for (const std::int64_t v : {qx, qz, yaw, horizon}) {
    h ^= static_cast<std::uint64_t>(v) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  }
  return h;
}

double nearest_viewpoint(const sim::AgentPose& p, const std::vector<Eigen::Vector2d>& viewpoints) {
  double best = HUGE_VAL;
  for (const auto& v : viewpoints) best = std::min(best, std::hypot(p.x - v.x(), p.z - v.y()));
  return best;
}

}  // namespace

const char* oracle_status_name(OracleStatus s) {
  switch (s) {
    case OracleStatus::kFound: return "found";
    case OracleStatus::kNoPath: return "no_path";
    case OracleStatus::kExpansionLimit: return "expansion_limit";
  }
  return "?";
}

bool is_goal(const sim::AgentPose& pose, double visible_fraction, const Eigen::Vector3d& target_center,
             const std::vector<Eigen::Vector2d>& viewpoints, const OracleOptions& options) {
  const double range = std::hypot(pose.x - target_center.x(), pose.z - target_center.z());
  return range >= options.min_range_m && range <= options.max_range_m &&
         nearest_viewpoint(pose, viewpoints) <= options.viewpoint_tolerance_m &&
         visible_fraction >= options.min_visible_fraction;
}

OracleResult find_shortest_view(const sim::AgentPose& start, const geometry::FreeSpace& free_space,
                                const sim::TargetViews& views, const Eigen::Vector3d& target_center,
                                const std::vector<Eigen::Vector2d>& viewpoints, const OracleOptions& options,
                                const sim::AgentOptions& agent, bool heuristic) {
  AOS_DEMAND(!viewpoints.empty());
  OracleResult result;
  const double step = agent.step_m;
  auto h = [&](const sim::AgentPose& p) {
    if (!heuristic) return 0;
    const double d = nearest_viewpoint(p, viewpoints) - options.viewpoint_tolerance_m;
    return d <= 0.0 ? 0 : static_cast<int>(std::ceil(d / step - 1e-9));
  };
  // Cheap part of the goal test first; visibility (hundreds of rays) only when it passes.
  const double tan_h = 2.0 * views.camera().tan_half_hfov(), tan_v = 2.0 * views.camera().tan_half_vfov();
  auto goal = [&](const sim::AgentPose& p, double& fraction) {
    if (!is_goal(p, 1.0, target_center, viewpoints, options)) return false;
    // A target whose centre is far outside the image (beyond twice the half-angle
    // tangents) cannot show the configured fraction: skip the rays.
    const Eigen::Vector3d c = sim::camera_pose_of(p, views.agent()).inverse() * target_center;
    if (!(c.z() > 0.0) || std::abs(c.x()) > tan_h * c.z() || std::abs(c.y()) > tan_v * c.z()) return false;
    ++result.visibility_queries;
    fraction = views.visible_fraction(p);
    return fraction >= options.min_visible_fraction;
  };

  std::vector<Node> nodes;
  std::unordered_map<std::uint64_t, int> index;
  // Open list ordered by (f, insertion order): deterministic.
  using Entry = std::pair<std::pair<int, int>, int>;  // ((f, order), node)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  int order = 0;
  nodes.push_back(Node{start, 0, -1, sim::Action::kMoveAhead});
  index.emplace(state_key(start, options.merge_m), 0);
  open.push({{h(start), order++}, 0});
  std::vector<bool> closed;
  while (!open.empty()) {
    const int current = open.top().second;
    open.pop();
    if (current < static_cast<int>(closed.size()) && closed[current]) continue;
    if (static_cast<int>(closed.size()) <= current) closed.resize(current + 1, false);
    closed[current] = true;
    const Node node = nodes[current];
    double fraction = 0.0;
    if (goal(node.pose, fraction)) {
      result.status = OracleStatus::kFound;
      result.final_pose = node.pose;
      result.final_visible_fraction = fraction;
      for (int n = current; nodes[n].parent >= 0; n = nodes[n].parent) result.actions.push_back(nodes[n].action);
      std::reverse(result.actions.begin(), result.actions.end());
      return result;
    }
    if (++result.expansions > options.max_expansions) {
      result.status = OracleStatus::kExpansionLimit;
      return result;
    }
    if (node.g >= options.max_length) continue;
    for (int a = 0; a < sim::kActionCount; ++a) {
      const sim::Action action = static_cast<sim::Action>(a);
      const sim::ActionOutcome out = sim::apply_action(node.pose, action, free_space, agent);
      if (!out.success) continue;  // collisions and failed looks change nothing
      const std::uint64_t key = state_key(out.pose, options.merge_m);
      const auto found = index.find(key);
      const int g = node.g + 1;
      if (found != index.end()) {
        Node& existing = nodes[found->second];
        if (existing.g <= g) continue;
        // A shorter path to a state still open: take it, and its exact pose, so that
        // replaying the returned actions reproduces the pose the goal test saw.
        existing.g = g, existing.parent = current, existing.action = action, existing.pose = out.pose;
        open.push({{g + h(existing.pose), order++}, found->second});
        continue;
      }
      const int id = static_cast<int>(nodes.size());
      nodes.push_back(Node{out.pose, g, current, action});
      index.emplace(key, id);
      open.push({{g + h(out.pose), order++}, id});
    }
  }
  result.status = OracleStatus::kNoPath;
  return result;
}

}  // namespace aos::benchmark
