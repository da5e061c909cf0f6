#pragma once
// TD-RL's target images (docs/baselines.md, "TD-RL"): the views that stand for the target
// categories, rendered in train rooms and encoded like observations.

#include <memory>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/detect/detector.h"
#include "src/plan/planner_model.h"

namespace aos::train {

/// For each target category in the paper's order, the first `per_category` train samples
/// of it (in the order given) from distinct rooms: the oracle's final view of the sample
/// (its start, then its oracle actions), analysed by `detector` and encoded by the
/// target-free encoder as a first step would be. Writes the features into the model's
/// word table (shape.target_images; column i is image i) and their provenance into
/// model.target_images. Deterministic in its inputs.
/// @throws InputError when a category has fewer than `per_category` rooms in `train`.
void attach_target_images(plan::PlannerModel& model, const std::vector<benchmark::Sample>& train,
                          std::shared_ptr<const detect::DetectorModel> detector, int per_category);

}  // namespace aos::train
