#pragma once
// World 2's camera noise (docs/simulator.md, "World 2"), after habitat-sim's noise models:
// - depth: RedwoodDepthNoiseModel (Choi et al. 2015), at half resolution as it is (each
//   even pixel's value fills its 2 x 2 block): the pixel reads the depth of a pixel
//   shifted by N(0, 1) * 0.25 px in x and y, its disparity 35.130 / d gets N(0, 1) *
//   0.027778 and is quantised to 1/8, d' = 35.130 * 8 / round(8 * disparity); no return at
//   10 m and past; and no return on the far side of a depth discontinuity (the projector's
//   shadow). The model's 640 x 480 distortion table is not modelled (no copy can be had).
// - RGB: GaussianNoiseModel, rgb + N(0, 1) * sigma * intensity on 0..1, clipped (the noise
//   rounded to whole levels of 255 before it is added).
// Both are scaled by noise_multiplier m: the jitter, the disparity noise and the RGB noise
// by m, and the disparity quantisation step (1/8) by m as well, so that the depth tends to
// the clean one as m goes to 0 (habitat's model keeps the step; at m = 1 the two agree);
// 0 leaves the frame clean. Deterministic in (seed,
// step): the normal deviates are read from one fixed table of 2^18 at offsets drawn from
// them, so a frame's noise costs no transcendental function.

#include <cstdint>
#include <span>
#include <vector>

#include "src/sim/world.h"

namespace aos::sim {

/// 2^18 standard normal deviates from a fixed seed (Box-Muller on SplitMix64).
std::span<const float> normal_table();

/// Redwood's disparity constant (its 640 x 480 camera's focal length times baseline).
inline constexpr float kRedwoodDisparity = 35.130f;

class SensorNoise {
 public:
  explicit SensorNoise(const SensorNoiseOptions& options = {}) : options_(options) {}

  /// Adds the noise of frame `step` of the episode seeded `seed` to an RGB-D frame of
  /// width x height, in place. Allocates only when the frame size grows.
  void apply(std::uint64_t seed, std::uint64_t step, int width, int height, std::span<std::uint8_t> rgb,
             std::span<float> depth);

  const SensorNoiseOptions& options() const { return options_; }
  /// New options; the buffers (and the shift table, if the jitter is the same) are kept.
  void set_options(const SensorNoiseOptions& options) { options_ = options; }

 private:
  SensorNoiseOptions options_;
  std::vector<float> clean_;  // the clean depth, read while the noisy one is written
  // Per normal table entry: the pixel shift and the RGB noise in whole levels, rounded
  // (tables shared by the process, looked up when the options change, not per frame).
  const std::int8_t* shifts_ = nullptr;
  const std::int8_t* levels_ = nullptr;
  float shifts_jitter_ = -1.0f, levels_scale_ = -1.0f;
};

}  // namespace aos::sim
