#pragma once
// What one episode of Algorithm 1 leaves behind, and the paper's metrics over episodes
// (docs/benchmark.md, "Metrics").
//
// Counting: step t = 1, 2, ... is "observe, predict, decide"; a stop at step t means t - 1
// actions were taken. An episode evaluated at budget T ends at the first stop t <= T, or
// at step T (budget exhausted). Its IoU is the exact IoU of the prediction at that step
// (0 without a prediction); success is IoU > 0.25.
//  - R@T: % of successful episodes.
//  - MIoU@T: mean IoU in %, 0 for failed episodes (paper: "set to 0 if the target object is
//    not successfully detected").
//  - MEL@T: mean episode length in steps, T for failed episodes.
//  - SPL: success * L / max(L, actions taken), L the oracle's shortest length in actions.

#include <optional>
#include <string>
#include <vector>

#include "geometry/oriented_box.h"

namespace aos::benchmark {

inline constexpr double kSuccessIou = 0.25;

struct StepRecord {
  int t = 1;                                        ///< 1-based step.
  std::optional<geometry::OrientedBox> prediction;  ///< The detector's box, if any.
  double iou = 0.0;                                 ///< Exact IoU with the target's box.
  double confidence = 0.0;                          ///< The stop controller's output.
  std::string action;                               ///< Action taken after this step ("" if none).
  bool collided = false;  ///< That action was a move refused by the free-space check.
  bool failed = false;    ///< That action was a look refused at the horizon limits.
};

struct EpisodeRecord {
  std::string sample_id;
  std::string difficulty;   ///< "easy", "moderate", "hard".
  std::string target;       ///< Target category name ("" in logs written before it was recorded).
  int oracle_length = 0;    ///< Shortest number of actions to a good view.
  geometry::OrientedBox target_box;
  std::vector<StepRecord> steps;  ///< Steps 1..n as run (n = stop step or the budget).
  std::optional<int> stop_step;   ///< Step at which the controller said stop.
};

/// The outcome of one episode at budget T.
struct EpisodeOutcome {
  bool success = false;
  double iou = 0.0;      ///< 0 if failed.
  int length = 0;        ///< Steps; T if failed.
  int actions = 0;       ///< Actions taken until the evaluated step.
  double spl = 0.0;
};

/// True when the episode's termination at budget T was wrong (the paper's Table 4 "stop
/// error"): it stopped at some t <= T with IoU <= 0.25, or it did not stop by T although
/// the prediction of some step t <= T had IoU > 0.25.
bool stop_error(const EpisodeRecord& record, int budget);

/// Evaluates a record at budget T (1 <= T). Records shorter than T without a stop are
/// evaluated at their last step.
EpisodeOutcome evaluate(const EpisodeRecord& record, int budget);

struct MetricValue {
  double value = 0.0;
  double ci_low = 0.0, ci_high = 0.0;  ///< 95% percentile bootstrap interval.
};

struct Metrics {
  int episodes = 0;
  MetricValue recall, miou, mel, spl;  ///< R and MIoU and SPL in percent, MEL in steps.
  MetricValue stop_error_rate;         ///< % of episodes with a wrong termination (stop_error).
};

struct MetricsOptions {
  int bootstrap_resamples = 1000;  ///< 0: no interval (ci_low = ci_high = value).
  std::uint64_t bootstrap_seed = 20211020;
};

/// Metrics over `records` at budget T: all of them when `subset` is empty or "all", else
/// the episodes whose difficulty ("easy", "moderate", "hard") or target category ("Box",
/// ...) is `subset`.
Metrics compute_metrics(const std::vector<EpisodeRecord>& records, int budget, const std::string& subset = "",
                        const MetricsOptions& options = {});

}  // namespace aos::benchmark
