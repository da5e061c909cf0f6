#pragma once
// The planner's visual features (the role ResNet-18 plays in the paper; docs/planner.md,
// "Observation features"): a fixed, documented map of what the agent sees and knows about
// itself. Agent-side only: it reads the learned detector's analysis of the current RGB-D
// frame, the depth image, the agent's own pose and its last action. No ground truth.
//
// Layout (kEncoderFeatureCount floats, kEncoderVersion):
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

#include <array>
#include <optional>

#include <Eigen/Core>

#include "src/detect/detector.h"

namespace aos::train {

inline constexpr int kEncoderFeatureCount = 72;
inline constexpr int kEncoderVersion = 1;

/// What the agent remembers of its own motion (reset at every episode start).
struct AgentMemory {
  sim::AgentPose start;
  int last_action = -1;  ///< -1: none yet.
  bool last_refused = false;
};

using EncodedObservation = Eigen::Matrix<float, kEncoderFeatureCount, 1>;

/// Encodes the frame `detector` has just analysed (ObjectDetector::analyse) with the
/// target's detection `detection` (from detect_in_analysed on the same frame).
void encode_observation(const sim::Observation& o, const detect::ObjectDetector& detector,
                        const std::optional<detect::Detection>& detection, sim::Category target,
                        const AgentMemory& memory, EncodedObservation& out);

}  // namespace aos::train
