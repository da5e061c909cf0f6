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
  // Struct of arrays, one value a pixel (row-major), so that the per-pixel loops vectorise
  // and stream: the world point (metres; NaN if no depth) and the unit normal facing the
  // camera (0 if unknown).
  std::vector<float> x, y, z;
  std::vector<float> nx, ny, nz;
  /// 0: no depth or no normal; 1: a normal, but the pixel lies on a face at most a pixel
  /// or two wide (its neighbours turn by more than 5 deg on both sides); 2: reliable.
  std::vector<std::uint8_t> valid;
  Eigen::Vector3f camera_W = Eigen::Vector3f::Zero();  ///< Camera centre, world frame.
  float focal_px = 1.0f;

  size_t size() const { return x.size(); }
  Eigen::Vector3f p_W(size_t i) const { return {x[i], y[i], z[i]}; }  ///< World point of pixel i.
  Eigen::Vector3f n_W(size_t i) const { return {nx[i], ny[i], nz[i]}; }  ///< Its normal.
  /// Squared distance between the world points of pixels i and j (Eigen's squaredNorm,
  /// whose order of additions the detector's bits depend on).
  float distance2(size_t i, size_t j) const { return (p_W(j) - p_W(i)).squaredNorm(); }

  // Scratch of compute_frame_points, kept to avoid allocating per frame.
  std::vector<float> valid_f_, turn_u_, turn_v_, column_;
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
