#pragma once
// Pictures of searches (the paper's Figure 7; docs/benchmark.md, "Figures"): an episode
// replayed from its sample's start and its recorded actions (the simulator is
// deterministic), drawn as a strip of RGB frames at key steps, each with the action taken
// after it and the predicted box projected into the image, beside the room's top-down map
// with the path, the true box, the final prediction and where the search ended.

#include <cstdint>
#include <string>
#include <vector>

#include "src/benchmark/episode.h"
#include "src/benchmark/sample.h"

namespace aos::benchmark {

struct EpisodeFigureOptions {
  int key_frames = 5;  ///< Frames in the strip: the start, evenly spaced steps, the last step.
  int budget = 30;     ///< T: the step the episode is judged at when it never stopped.
};

/// The steps (1-based) shown for an episode of n steps: min(key_frames, n) of them, the
/// first and the n-th included, evenly spaced, increasing.
std::vector<int> key_steps(int n, int key_frames);

/// Figure 7 for one episode, as PNG bytes.
/// @throws InputError when the record is not the sample's, or when replaying its actions
/// does not reproduce a recorded collision or refused look (a log of another benchmark).
std::vector<std::uint8_t> episode_figure_png(const Sample& sample, const EpisodeRecord& record,
                                             const EpisodeFigureOptions& options = {});

/// The episodes to draw: per target category in the order of sim's categories, the first
/// successful search (at `budget`) of at least `min_steps` steps in record order, then the
/// second of each, ... until `count`; failures fill in when those run out, then the
/// shorter successes. Indices into `records`, in the order chosen.
std::vector<size_t> figure_episodes(const std::vector<EpisodeRecord>& records, int count, int budget,
                                    int min_steps = 5);

}  // namespace aos::benchmark
