#pragma once
// The planner's visual features (the role ResNet-18 plays in the paper; docs/planner.md,
// "Observation features"): a fixed, documented map of what the agent sees and knows about
// itself. Agent-side only: it reads the learned detector's analysis of the current RGB-D
// frame, the depth image, the agent's own pose and its last action. No ground truth.
//
// Layout (encoder_feature_count(version) floats; version 1 is the first 72):
//   [ 0, 16)  target evidence: max p(target) of the proposals whose image box centre lies
//             in each cell of a 4 x 4 grid over the image (row-major, top row first)
//   [16, 22)  max p(class) over all proposals, for each of the six categories
//   [22, 30)  the detection of the target: present, p(target), the controller's predicted
//             IoU, bearing (x / z in the camera frame, clamped to [-2, 2]), range / 5 m,
//             height of the box centre / 2 m, image centre u and v in [-1, 1]
//   [30, 54)  depth on a 3 x 4 grid: mean and minimum depth / 5 m per cell (clamped to 1;
//             pixels without depth count as 1)
//   [54, 58)  horizon one-hot (-30, 0, 30, 60)
//   [58, 67)  last action one-hot (8 actions, then "none" at the episode's start)
//   [67]      the last action was refused (a collision or a look past the limits)
//   [68, 72)  pose relative to the episode's start: the displacement in the current heading
//             frame (right, ahead) / 5 m, sin and cos of the yaw change
// Version 2 adds the spatial memory (AgentMemory's top-down map, built from the depth
// frames seen so far and the agent's own poses), read around the agent in 8 sectors of
// 45 deg (sector 0 straight ahead, then clockwise):
//   [72, 88)  share of the map cells observed (floor, obstacle or crossed by a view ray),
//             per sector, at 0.5-2 m (8) then 2-4 m (8)
//   [88, 96)  share of the cells at 0.5-2 m whose floor was seen and no obstacle, per sector
//   [96]      steps spent in the agent's current map cell / 8 (clamped to 1)
//   [97]      map cells the agent has stood in / 64 (clamped to 1)
//   [98, 104) the best target detection seen so far (highest predicted IoU): present,
//             p(target), predicted IoU, sin and cos of its bearing from the current
//             heading, range / 5 m (clamped to 2)
// Version 3 knows nothing of the target (TD-RL, which is given the target as an image
// encoded by the same map; docs/baselines.md), 138 floats:
//   [0, 96)   class evidence: for each of the six categories in order, max p(class) of
//             the proposals whose image box centre lies in each cell of the 4 x 4 grid
//   [96, 120) the depth grid of version 1's [30, 54)
//   [120, 138) version 1's [54, 72): horizon, last action, refused, pose
// Version 4 adds to version 1 the raised level surfaces in view, where the small targets
// stand (tables, seats, shelves, cabinet tops), from the depth image and the camera pose:
//   [72, 80)  per image column band (4, left to right): the share of its sampled pixels on
//             a level surface 0.2-1 m high (4), then 1-2 m high (4)
//   [80, 84)  per column band: horizontal range of the nearest such pixel / 5 m (1 if none)

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "src/detect/detector.h"

namespace aos::plan {

/// Versions 1-4 are the fixed features (encode_observation); 5 and 6 are the camera image
/// for the CNN encoder (image_observation.h: 64 x 64 RGB, then RGB-D).
inline constexpr int kLatestEncoderVersion = 6;
inline constexpr int kLatestFixedEncoderVersion = 4;
/// What configs/planner.yaml and the shipped planners use: version 2 did not measure
/// better on val (docs/planner.md, "Observation features").
inline constexpr int kDefaultEncoderVersion = 1;
inline constexpr int kMaxEncoderFeatureCount = 138;
/// The version whose features do not depend on the target (TD-RL's).
inline constexpr int kTargetFreeEncoderVersion = 3;

/// Feature count of an encoder version (1: 72, 2: 104, 3: 138, 4: 84, 5: 12,288, 6: 16,384).
/// @throws InputError for others.
int encoder_feature_count(int version);

/// What the agent remembers of its own motion and of what it has seen (reset at every
/// episode start). The map is a top-down grid anchored at the start position.
struct AgentMemory {
  static constexpr int kMapCells = 64;       ///< Cells a side.
  static constexpr double kCellM = 0.25;     ///< Cell size (the move step).
  static constexpr std::uint8_t kSeen = 1, kFloor = 2, kObstacle = 4;

  sim::AgentPose start;
  int last_action = -1;  ///< -1: none yet.
  bool last_refused = false;
  std::array<std::uint8_t, kMapCells * kMapCells> map{};     ///< kSeen | kFloor | kObstacle.
  std::array<std::uint8_t, kMapCells * kMapCells> visits{};  ///< Steps spent in each cell (<= 255).
  int cells_visited = 0;
  bool target_seen = false;
  float target_probability = 0.0f, target_confidence = 0.0f;
  double target_x = 0.0, target_z = 0.0;  ///< World position of the best detection's centre.

  /// Starts an episode at `pose`: everything forgotten.
  void begin(const sim::AgentPose& pose);
  /// Map cell of a world position, -1 outside the map.
  int cell_of(double x, double z) const;
  /// Records one time step's frame (once per step; a refused action's unchanged frame is
  /// recorded again, which only counts the step spent in the cell).
  void record(const sim::Observation& o, const std::optional<detect::Detection>& detection);
};

using EncodedObservation = Eigen::Matrix<float, kMaxEncoderFeatureCount, 1>;

/// A policy's bookkeeping at step t of an episode: begins `memory` at the first step, else
/// records whether the last action was refused (an unchanged pose: every action that
/// succeeds changes it, which is what the training environment reads off the step result).
void note_step(AgentMemory& memory, sim::AgentPose& last_pose, const sim::AgentPose& pose, int t);

/// Encodes the frame `detector` has just analysed (ObjectDetector::analyse) with the
/// target's detection `detection` (from detect_in_analysed on the same frame) into the
/// first encoder_feature_count(version) entries of `out` (the rest are zero). Version 2
/// reads `memory` after memory.record on this frame; version 3 reads neither `target`
/// nor `detection`.
void encode_observation(const sim::Observation& o, const detect::ObjectDetector& detector,
                        const std::optional<detect::Detection>& detection, sim::Category target,
                        const AgentMemory& memory, int version, EncodedObservation& out);

}  // namespace aos::plan
