#pragma once
// Training the planner (docs/planner.md): imitation of the Ipopt-viewpoint expert
// (behaviour cloning, then DAgger) and A2C with the cost-sensitive active search reward.
//
// Both write atomically, next to the model file `out`:
//   <out>               the model (docs/formats.md, "Planner model")
//   <out>.ckpt          the checkpoint --resume continues from
//   <out>.journal       imitation: the expert's sequences and roll-outs of the stage in
//                       progress, each as it is done (removed when the run is done)
//   <stem>_curves.csv   learning curve points (one per checkpoint), and <stem>_curves.png
// Determinism: the same config, seed, inputs and `chunks` give the same bytes whatever the
// thread count (work is split into the config's fixed chunks; their gradients are summed in
// chunk order).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/evaluation.h"
#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"
#include "train/checkpoint_clock.h"
#include "train/planner_config.h"
#include "src/plan/planner_model.h"

namespace aos::train {

struct PlannerTrainingOptions {
  std::filesystem::path out;  ///< The model file; the checkpoint and curves go beside it.
  int threads = 2;
  bool resume = false;        ///< Continue from <out>.ckpt.
  /// Wall time between A2C checkpoints at most (besides those at the curve points).
  double checkpoint_seconds = kDefaultCheckpointSeconds;
  std::string detector_model_hash;
  /// One progress line (about every 2 s) or a summary line; printed by the tool.
  std::function<void(const std::string&, bool progress)> log;
  /// Tests: stop (without the final model) after this many A2C updates; < 0: never.
  std::int64_t stop_after_updates = -1;
};

std::filesystem::path checkpoint_path(const std::filesystem::path& out);
/// <out>.journal: the imitation stage's items in progress (removed when the run is done).
std::filesystem::path journal_path(const std::filesystem::path& out);
std::filesystem::path curves_csv_path(const std::filesystem::path& out);
std::filesystem::path curves_png_path(const std::filesystem::path& out);

/// Behaviour cloning on the expert's trajectories from every train sample's start, then
/// DAgger rounds. `init` (optional) gives the starting weights. Returns the model (also
/// written to `out`).
plan::PlannerModel pretrain_planner(const PlannerConfig& config, const benchmark::BenchmarkConfig& benchmark,
                              std::shared_ptr<const detect::DetectorModel> detector,
                              const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                              const plan::PlannerModel* init, const PlannerTrainingOptions& options);

/// A2C from `init` (fresh weights without one) for the config's env-step budget.
plan::PlannerModel train_planner_a2c(const PlannerConfig& config, std::shared_ptr<const detect::DetectorModel> detector,
                               const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                               const plan::PlannerModel* init, const PlannerTrainingOptions& options);

/// The model a checkpoint holds (its weights and header as of that checkpoint), e.g. to
/// evaluate a run that is still going. @throws InputError for a bad checkpoint file.
plan::PlannerModel checkpoint_model(const std::filesystem::path& checkpoint);

/// An 8-action model with a 9th action "Stop" added (NC-CSASR from pretrained weights: the
/// expert has no stop action). The new policy row has zero weights and bias `stop_bias`
/// (p(Stop) about 1.5 % at the default -2.5 when the other logits are near zero); every
/// other parameter is copied.
plan::PlannerModel with_stop_action(const plan::PlannerModel& model, float stop_bias = -2.5f);

/// A fresh model of the config's shape (initialised weights, stage "init").
plan::PlannerModel initial_planner_model(const PlannerConfig& config, const std::string& detector_model_hash);
/// initial_planner_model, with TD-RL's target images attached when the config has them
/// (baselines/td_rl_targets.h: rendered in `train`'s rooms, encoded with `detector`).
plan::PlannerModel initial_planner_model(const PlannerConfig& config, const std::string& detector_model_hash,
                                         const std::vector<benchmark::Sample>& train,
                                         std::shared_ptr<const detect::DetectorModel> detector);

/// R@30 (in %) of the planner on `val` with the learned detector and stop controller
/// (or the policy's stop action), 2 threads by default.
double validation_recall(const plan::PlannerModel& model, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& val, int threads);

/// What validation_recall keeps between calls when given one (A2C's curve points): the
/// evaluation's workers and the copy of the model their planner reads, updated in place,
/// so that a validation allocates nothing once the first has run (the same R@30).
struct ValidationCache {
  std::shared_ptr<plan::PlannerModel> model;
  benchmark::EvaluationWorkers workers;
};
double validation_recall(const plan::PlannerModel& model, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& val, int threads, ValidationCache* cache);

/// Every k-th val sample, `count` in all (spread over rooms and categories).
std::vector<benchmark::Sample> validation_subset(const std::vector<benchmark::Sample>& val, int count);

struct CurvePoint {
  std::string stage;  ///< "bc", "dagger", "a2c".
  std::int64_t env_steps = 0, updates = 0;
  double seconds = 0.0;
  double mean_return = 0.0, success_rate = 0.0, mean_length = 0.0;  ///< Training episodes.
  double val_recall = -1.0;  ///< R@30 on the validation subset (%), -1 when not measured.
};

/// The points as the checkpoints store them ([stage, env_steps, updates, seconds,
/// mean_return, success_rate, mean_length, val_recall] per point), and back.
nlohmann::json curves_json(const std::vector<CurvePoint>& points);
std::vector<CurvePoint> curves_from_json(const nlohmann::json& j);

/// CSV (one header line, a line per point) and a PNG of return, success and val R@30
/// against env steps.
void write_curves(const std::filesystem::path& out, const std::vector<CurvePoint>& points);

/// Reads a curves CSV written by write_curves. @throws InputError "FILE:LINE: problem".
std::vector<CurvePoint> read_curves(const std::filesystem::path& csv);

/// One PNG comparing runs: val R@30 and training success against A2C env steps, one
/// colour per run (imitation points drawn at 0 env steps); `runs` are (label, points).
void write_comparison_plot(const std::filesystem::path& png,
                           const std::vector<std::pair<std::string, std::vector<CurvePoint>>>& runs);

}  // namespace aos::train
