#pragma once
// What the CNN planner looks at (docs/planner.md, "The CNN encoder"): occlusion
// sensitivity (Zeiler and Fergus, 2014). At one step of a search, each square patch of the
// 64 x 64 image the CNN sees is in turn replaced by the image's mean colour, and the drop
// in the probability of the action the planner took is recorded; a pixel's value is the
// mean drop of the patches that cover it. All the occluded images go through the network
// as one batch, from the step's recurrent state.
//
// occlusion_figure_png replays a logged search (aos_eval --episodes) and draws, at its key
// steps, the image the CNN saw above the same image under its occlusion map.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "src/benchmark/episode.h"
#include "src/benchmark/sample.h"
#include "src/plan/planner_model.h"

namespace aos::plan {

struct OcclusionOptions {
  int patch = 12;   ///< Side of the grey square, in pixels of the 64 x 64 image.
  int stride = 4;   ///< Between patch positions.
};

struct OcclusionMap {
  float probability = 0.0f;  ///< p(action) on the whole image.
  /// 64 x 64, row-major (y, x): the mean drop of p(action) when a patch over the pixel is
  /// occluded (negative: occluding it makes the action more likely).
  Eigen::MatrixXf drop;
};

/// The occlusion map of `action` at one step: `image` is the step's observation (the
/// model's features, kCnnImageSize^2 x channels), h and c the recurrent state before it,
/// `time` the network's time index. @throws InputError for a model without the CNN or
/// with target images.
OcclusionMap occlusion_map(const PlannerModel& model, const float* image, int target, const Eigen::VectorXf& h,
                           const Eigen::VectorXf& c, int time, int action, const OcclusionOptions& options = {});

struct OcclusionFigureOptions {
  int key_frames = 5;  ///< Steps drawn: the first, evenly spaced ones, the last.
  int budget = 30;     ///< The step an episode that never stopped is judged at.
  int scale = 3;       ///< Each 64 x 64 image drawn at 3 x.
  OcclusionOptions occlusion;
};

/// The figure of one logged search of `model` (a CNN planner with the word target) on
/// `sample`, as PNG bytes. The recurrent state is rebuilt by running the network along the
/// recorded actions. @throws InputError when the record is not the sample's or does not
/// replay.
std::vector<std::uint8_t> occlusion_figure_png(const PlannerModel& model, const benchmark::Sample& sample,
                                               const benchmark::EpisodeRecord& record,
                                               const OcclusionFigureOptions& options = {});

}  // namespace aos::plan
