#include "src/plan/frontier_policy.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"

namespace aos::plan {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStepM = 0.25;           // the agent's move (sim::AgentOptions)
constexpr double kBodyRadiusM = 0.2;      // the agent's disc
constexpr double kCameraHeightM = 1.575;  // above the floor
constexpr int kExploreHorizon = 30;       // sees the floor from 0.42 m and the walls' tops

Eigen::Vector2d heading(int yaw) {
  const double a = yaw * 45.0 * kPi / 180.0;
  return {std::sin(a), std::cos(a)};
}

int yaw_index(double yaw_deg) { return static_cast<int>(std::lround(yaw_deg / 45.0)) & 7; }

// The unit direction a move takes at yaw index `yaw` (sim::apply_action's frame: right is
// the camera's +x), zero for turns and looks.
Eigen::Vector2d move_direction(sim::Action a, int yaw) {
  const Eigen::Vector2d ahead = heading(yaw), right(-ahead.y(), ahead.x());
  switch (a) {
    case sim::Action::kMoveAhead: return ahead;
    case sim::Action::kMoveBack: return -ahead;
    case sim::Action::kMoveRight: return right;
    case sim::Action::kMoveLeft: return -right;
    default: return Eigen::Vector2d::Zero();
  }
}

}  // namespace

FrontierPolicy::FrontierPolicy(std::shared_ptr<detect::ObjectDetector> detector, FrontierOptions options)
    : detector_(std::move(detector)), options_(options) {
  AOS_DEMAND(detector_ != nullptr);
  AOS_DEMAND(options_.cell_m > 0.0 && options_.map_cells >= 16 && options_.pixel_stride >= 1);
  const size_t cells = static_cast<size_t>(options_.map_cells) * options_.map_cells;
  map_.assign(cells, kUnknown);
  stamp_.assign(cells * 8, 0);
  nodes_.reserve(static_cast<size_t>(options_.max_expansions) * 6 + 8);
}

void FrontierPolicy::begin_episode(const std::string&, std::uint64_t seed) {
  rng_ = Random(mix_seed(seed, 0xF207));
  std::fill(map_.begin(), map_.end(), kUnknown);
  goal_.reset();
  dropped_.clear();
  steps_at_goal_ = 0;
  last_action_.reset();
  detector_->forget();
  origin_.setConstant(std::nan(""));  // set from the first observation's pose
}

Eigen::Vector2i FrontierPolicy::cell_of(double x, double z) const {
  return {static_cast<int>(std::floor((x - origin_.x()) / options_.cell_m)),
          static_cast<int>(std::floor((z - origin_.y()) / options_.cell_m))};
}

std::uint8_t FrontierPolicy::at(const Eigen::Vector2i& c) const {
  const int n = options_.map_cells;
  if (c.x() < 0 || c.y() < 0 || c.x() >= n || c.y() >= n) return kOccupied;  // the map's edge is a wall
  return map_[static_cast<size_t>(c.y()) * n + c.x()];
}

void FrontierPolicy::mark_ray(const Eigen::Vector2i& from, const Eigen::Vector2i& to, bool end_occupied) {
  const int n = options_.map_cells;
  auto mark = [&](int x, int y, std::uint8_t state) {
    if (x < 0 || y < 0 || x >= n || y >= n) return false;
    std::uint8_t& m = map_[static_cast<size_t>(y) * n + x];
    if (m != kOccupied) m = state;  // obstacles stay: a ray may pass over a low one
    return true;
  };
  // Bresenham from `from` to the cell before `to`, then `to` itself.
  int x = from.x(), y = from.y();
  const int dx = std::abs(to.x() - x), dy = -std::abs(to.y() - y);
  const int sx = x < to.x() ? 1 : -1, sy = y < to.y() ? 1 : -1;
  int error = dx + dy;
  while (x != to.x() || y != to.y()) {
    if (!mark(x, y, kFree)) return;
    const int e2 = 2 * error;
    if (e2 >= dy) error += dy, x += sx;
    if (e2 <= dx) error += dx, y += sy;
  }
  mark(x, y, end_occupied ? kOccupied : kFree);
}

void FrontierPolicy::integrate(const sim::Observation& o) {
  const Eigen::Vector3d eye = o.X_WC.translation();
  if (std::isnan(origin_.x())) {
    const double half = 0.5 * options_.map_cells * options_.cell_m;
    origin_ = Eigen::Vector2d(eye.x() - half, eye.z() - half);
  }
  const Eigen::Vector2i from = cell_of(eye.x(), eye.z());
  const double f = o.intrinsics.focal_px(), cx = 0.5 * o.width, cy = 0.5 * o.height;
  const Eigen::Matrix3d R = o.X_WC.linear();
  const int stride = options_.pixel_stride;
  for (int v = stride / 2; v < o.height; v += stride) {
    for (int u = stride / 2; u < o.width; u += stride) {
      const double d = o.depth[static_cast<size_t>(v) * o.width + u];
      if (!(d > 0.0)) continue;
      const Eigen::Vector3d p = eye + R * Eigen::Vector3d((u + 0.5 - cx) / f * d, (v + 0.5 - cy) / f * d, d);
      if (p.y() >= options_.obstacle_top_m) continue;  // above every obstacle: says nothing of the floor
      mark_ray(from, cell_of(p.x(), p.z()), p.y() >= options_.floor_m);
    }
  }
  // Where the agent stands is free: the cells whose centres its disc covers.
  const double r = kBodyRadiusM;
  const Eigen::Vector2i lo = cell_of(eye.x() - r, eye.z() - r), hi = cell_of(eye.x() + r, eye.z() + r);
  const int n = options_.map_cells;
  for (int cz = std::max(lo.y(), 0); cz <= std::min(hi.y(), n - 1); ++cz) {
    for (int cx = std::max(lo.x(), 0); cx <= std::min(hi.x(), n - 1); ++cx) {
      if ((cell_centre({cx, cz}) - Eigen::Vector2d(eye.x(), eye.z())).norm() < r) {
        map_[static_cast<size_t>(cz) * n + cx] = kFree;
      }
    }
  }
}

bool FrontierPolicy::body_free(double x, double z) const {
  const double r = kBodyRadiusM + options_.body_margin_m;
  const Eigen::Vector2i lo = cell_of(x - r, z - r), hi = cell_of(x + r, z + r);
  for (int cz = lo.y(); cz <= hi.y(); ++cz) {
    for (int cx = lo.x(); cx <= hi.x(); ++cx) {
      // The cell's nearest point to the centre within r: the disc overlaps the cell.
      const double x0 = origin_.x() + cx * options_.cell_m, z0 = origin_.y() + cz * options_.cell_m;
      const double nx = std::clamp(x, x0, x0 + options_.cell_m), nz = std::clamp(z, z0, z0 + options_.cell_m);
      if ((nx - x) * (nx - x) + (nz - z) * (nz - z) > r * r) continue;
      if (at({cx, cz}) == kOccupied) return false;
    }
  }
  return true;
}

bool FrontierPolicy::faces_frontier(const Pose& p) const {
  // Unknown cells ahead (within +-30 deg) that a straight line reaches without an obstacle.
  for (const double angle : {0.0, -30.0, 30.0}) {
    const double a = (p.yaw * 45.0 + angle) * kPi / 180.0;
    const Eigen::Vector2d dir(std::sin(a), std::cos(a));
    for (double s = options_.cell_m; s <= options_.frontier_view_m; s += options_.cell_m) {
      const std::uint8_t c = at(cell_of(p.x + s * dir.x(), p.z + s * dir.y()));
      if (c == kOccupied) break;
      if (c == kUnknown && s >= 0.5) return true;  // nearer unknown cells lie below the view
    }
  }
  return false;
}

bool FrontierPolicy::views_goal(const Pose& p) const {
  const Eigen::Vector2d d(goal_->x() - p.x, goal_->z() - p.z);
  const double distance = d.norm();
  if (distance < options_.view_min_m || distance > options_.view_max_m) return false;
  return d.dot(heading(p.yaw)) > distance * std::cos(22.5 * kPi / 180.0);  // the nearest of the 8 yaws
}

template <class GoalTest>
std::optional<sim::Action> FrontierPolicy::first_step_to(const Pose& start, GoalTest goal_test) {
  if (++generation_ == 0) {  // the stamps wrapped: clear them once
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    generation_ = 1;
  }
  const int n = options_.map_cells;
  auto visit = [&](const Pose& p) {
    const Eigen::Vector2i c = cell_of(p.x, p.z);
    if (c.x() < 0 || c.y() < 0 || c.x() >= n || c.y() >= n) return false;
    std::uint32_t& s = stamp_[(static_cast<size_t>(c.y()) * n + c.x()) * 8 + static_cast<size_t>(p.yaw)];
    if (s == generation_) return false;
    s = generation_;
    return true;
  };
  nodes_.clear();
  visit(start);
  nodes_.push_back({start, -1, sim::Action::kRotateLeft});
  static constexpr sim::Action kMoves[] = {sim::Action::kMoveAhead, sim::Action::kRotateLeft, sim::Action::kRotateRight,
                                           sim::Action::kMoveLeft,  sim::Action::kMoveRight,  sim::Action::kMoveBack};
  for (size_t head = 0; head < nodes_.size() && static_cast<int>(head) < options_.max_expansions; ++head) {
    const Node node = nodes_[head];
    for (const sim::Action a : kMoves) {
      Pose next = node.pose;
      const Eigen::Vector2d move = move_direction(a, node.pose.yaw);
      if (a == sim::Action::kRotateLeft) next.yaw = (next.yaw + 1) & 7;
      if (a == sim::Action::kRotateRight) next.yaw = (next.yaw + 7) & 7;
      if (move.squaredNorm() > 0) {
        next.x += kStepM * move.x(), next.z += kStepM * move.y();
        if (!body_free(next.x, next.z) || !body_free(0.5 * (next.x + node.pose.x), 0.5 * (next.z + node.pose.z))) {
          continue;
        }
      }
      if (!visit(next)) continue;
      const sim::Action first = node.parent < 0 ? a : node.first;
      if (goal_test(next)) return first;
      nodes_.push_back({next, static_cast<int>(head), first});
    }
  }
  return std::nullopt;
}

sim::Action FrontierPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  const sim::Action action = choose(o, target, t);
  last_action_ = action;
  last_pose_ = o.pose;
  return action;
}

void FrontierPolicy::remember_refusal(const sim::Observation& o) {
  if (!last_action_ || static_cast<int>(*last_action_) > static_cast<int>(sim::Action::kMoveRight)) return;
  if (o.pose.x != last_pose_.x || o.pose.z != last_pose_.z) return;
  const Eigen::Vector2d move = move_direction(*last_action_, yaw_index(o.pose.yaw_deg));
  const Eigen::Vector2i c = cell_of(o.pose.x + kStepM * move.x(), o.pose.z + kStepM * move.y());
  const int n = options_.map_cells;
  if (c.x() >= 0 && c.y() >= 0 && c.x() < n && c.y() < n) map_[static_cast<size_t>(c.y()) * n + c.x()] = kOccupied;
}

sim::Action FrontierPolicy::choose(const sim::Observation& o, sim::Category target, int) {
  integrate(o);
  remember_refusal(o);
  detector_->analyse_once(o);
  const std::optional<detect::Detection> detection = detector_->detect_in_analysed(target);
  if (detection && detection->confidence >= options_.report_confidence) {
    const Eigen::Vector3d c = detection->box.center;
    const bool given_up = std::any_of(dropped_.begin(), dropped_.end(), [&](const Eigen::Vector3d& d) {
      return std::hypot(d.x() - c.x(), d.z() - c.z()) < 0.5;
    });
    if (!given_up) {
      if (!goal_) steps_at_goal_ = 0;
      goal_ = c;
    }
  }
  const Pose here{o.pose.x, o.pose.z, yaw_index(o.pose.yaw_deg)};
  auto drop_goal = [&] {
    dropped_.push_back(*goal_);
    goal_.reset();
    steps_at_goal_ = 0;
  };
  if (goal_) {
    if (views_goal(here)) {
      // The horizon that centres the box: the nearest of 0, 30, 60 deg to its pitch.
      const double distance = std::hypot(goal_->x() - here.x, goal_->z() - here.z);
      const double pitch = std::atan2(kCameraHeightM - goal_->y(), distance) * 180.0 / kPi;
      const int wanted = std::clamp(static_cast<int>(std::lround(pitch / 30.0)) * 30, 0, 60);
      if (o.pose.horizon_deg < wanted) return sim::Action::kLookDown;
      if (o.pose.horizon_deg > wanted) return sim::Action::kLookUp;
      // In view and the controller has not stopped yet: a step closer, while that is allowed.
      if (++steps_at_goal_ <= options_.patience_steps) {
        const Eigen::Vector2d ahead = heading(here.yaw);
        const double nx = here.x + kStepM * ahead.x(), nz = here.z + kStepM * ahead.y();
        if (distance - kStepM >= options_.view_min_m && body_free(nx, nz)) return sim::Action::kMoveAhead;
      }
      drop_goal();
    } else if (const auto step = first_step_to(here, [&](const Pose& p) { return views_goal(p); })) {
      return *step;
    } else {
      drop_goal();
    }
  }
  if (o.pose.horizon_deg < kExploreHorizon) return sim::Action::kLookDown;
  if (o.pose.horizon_deg > kExploreHorizon) return sim::Action::kLookUp;
  if (const auto step = first_step_to(here, [&](const Pose& p) { return faces_frontier(p); })) return *step;
  // No frontier within reach of the map: wander, among the moves the map allows.
  int allowed[6], count = 0;
  for (int a = 0; a < 4; ++a) {  // the four moves
    const Eigen::Vector2d move = move_direction(static_cast<sim::Action>(a), here.yaw);
    if (body_free(here.x + kStepM * move.x(), here.z + kStepM * move.y())) allowed[count++] = a;
  }
  allowed[count++] = static_cast<int>(sim::Action::kRotateLeft);
  allowed[count++] = static_cast<int>(sim::Action::kRotateRight);
  return static_cast<sim::Action>(allowed[rng_.index(count)]);
}

}  // namespace aos::plan
