#pragma once
// CMP's map (Gupta et al. 2017; docs/baselines.md, "CMP"): a top-down map built from depth
// and egomotion, read egocentrically. The agent's own information only: the depth image,
// the intrinsics, its own pose (the egomotion) and the detector's output.
//
// An allocentric accumulator, centred on the episode's first pose, counts for each cell
// the depth rays that passed through it (free) and ended in it above the floor
// (occupied); the target channel keeps the largest controller confidence of a detection
// whose box centre fell in the cell, and the belief channel the largest p(target) the
// detector gave any proposal centred there (its evidence for the category, before any
// detection). `crop` samples it around the agent, rotated so that row 0 is ahead, at the
// accumulator's cell or at a coarser one (CMP's second scale): the value iteration
// networks' input (src/plan/cmp_network.h).

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "geometry/oriented_box.h"
#include "src/sim/env.h"

namespace aos::plan {

struct EgocentricMapOptions {
  double cell_m = 0.25;           ///< The move lattice's step: one cell per move.
  int size = 15;                  ///< Cells along each side of the crop (odd; 3.75 m).
  int world_cells = 160;          ///< The accumulator is world_cells^2 (40 m), centred on the start.
  int pixel_stride = 6;           ///< Depth pixels used: every stride-th in u and v.
  double floor_m = 0.05;          ///< Points below this height are floor (the ray was free).
  double obstacle_top_m = 1.8;    ///< Points between floor_m and this are obstacles.
};

class EgocentricMap {
 public:
  /// The crop's channels, in order.
  enum Channel : int { kFree = 0, kOccupied = 1, kUnseen = 2, kTarget = 3, kBelief = 4 };
  static constexpr int kChannels = 5;

  explicit EgocentricMap(EgocentricMapOptions options = {});

  const EgocentricMapOptions& options() const { return options_; }
  /// Forgets everything (a new episode); the next frame centres the accumulator.
  void reset();
  /// Adds a frame's depth seen from its pose.
  void integrate(const sim::Observation& o);
  /// Marks a detection: the cell of the box's centre keeps the largest confidence seen.
  void add_detection(const geometry::OrientedBox& box, double confidence);
  /// Marks the detector's evidence: the cell of world (x, z) keeps the largest p(target).
  void add_evidence(double x, double z, float probability);
  /// The crop around `pose` (kChannels x size x size, channel-major, row-major; row 0
  /// ahead, column 0 left, the agent in the centre cell). Free and occupied are the
  /// fractions of the rays that crossed or ended in the cell; unseen is 1 where no ray did.
  /// With `scale` > 1 (odd) a crop cell spans scale x scale accumulator cells: their rays
  /// are summed, the target and belief are their largest; `size` 0 is options().size.
  void crop(const sim::AgentPose& pose, float* out, int scale = 1, int size = 0) const;

  /// The accumulator cell of world (x, z), or nullopt outside (for tests).
  std::optional<Eigen::Vector2i> cell_of(double x, double z) const;
  /// Rays that crossed / ended in a cell (for tests).
  float free_count(const Eigen::Vector2i& c) const { return free_[index(c)]; }
  float occupied_count(const Eigen::Vector2i& c) const { return occupied_[index(c)]; }

 private:
  size_t index(const Eigen::Vector2i& c) const {
    return static_cast<size_t>(c.y()) * static_cast<size_t>(options_.world_cells) + static_cast<size_t>(c.x());
  }
  void trace(const Eigen::Vector2d& from, const Eigen::Vector2d& to, bool ends_on_obstacle);

  EgocentricMapOptions options_;
  bool centred_ = false;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // world (x, z) of cell (0, 0)'s corner
  std::vector<float> free_, occupied_, target_, belief_;
};

}  // namespace aos::plan
