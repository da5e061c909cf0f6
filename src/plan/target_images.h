#pragma once
// TD-RL's targets given as images (docs/baselines.md, "TD-RL"): which rendered view of a
// train-room instance of the target category an episode is shown. The images' features
// live in the planner model (its word table); this is their provenance and the choice.

#include <cstdint>
#include <string>
#include <vector>

#include "src/sim/scene.h"

namespace aos::plan {

struct TargetImage {
  sim::Category category = sim::Category::kBox;
  int room = 0;        ///< The train room it was rendered in.
  std::string sample;  ///< The train sample whose best viewpoint it is seen from.

  bool operator==(const TargetImage&) const = default;
};

/// The index in `images` of the image shown for an episode of `category`: one of that
/// category's images, chosen by `key` (deterministic), skipping those rendered in
/// `avoid_room` while any other remains (training: another instance than the episode's).
/// @throws InputError when `images` has none of `category`.
int pick_target_image(const std::vector<TargetImage>& images, sim::Category category, std::uint64_t key,
                      int avoid_room = -1);

}  // namespace aos::plan
