#pragma once
// Per-pixel 3D geometry of one RGB-D frame in the world frame (docs/detector.md,
// "Proposals"): the back-projected point p_W of every pixel with depth, and a unit surface
// normal from the neighbours on the flatter side. Agent-side only: built from the
// observation's depth, intrinsics and the agent's own camera pose.

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "src/sim/env.h"

namespace aos::detect {

struct FramePoints {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> p_W;     ///< World point of each pixel (metres); NaN if no depth.
  std::vector<Eigen::Vector3f> n_W;     ///< Unit normal facing the camera; 0 if unknown.
  /// 0: no depth or no normal; 1: a normal, but the pixel lies on a face at most a pixel
  /// or two wide (its neighbours turn by more than 5 deg on both sides); 2: reliable.
  std::vector<std::uint8_t> valid;
  Eigen::Vector3f camera_W = Eigen::Vector3f::Zero();  ///< Camera centre, world frame.
  float focal_px = 1.0f;

  // Scratch of compute_frame_points, kept to avoid allocating per frame.
  std::vector<float> x_, y_, z_, nx_, ny_, nz_, valid_f_, turn_u_, turn_v_, column_;
};

struct FramePointOptions {
  /// No normal (valid 0) for points below this height: the floor, which the proposals
  /// drop by height alone. -inf computes every normal.
  float skip_below_m = -INFINITY;
};

/// Fills `out` from the observation, resizing its buffers only when the image size
/// changes (no allocation per frame otherwise).
void compute_frame_points(const sim::Observation& o, FramePoints& out, const FramePointOptions& options = {});

}  // namespace aos::detect
