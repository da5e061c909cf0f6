#pragma once
// CMP's reinforcement stage (docs/baselines.md, "CMP"): A2C on CSASR's reward from the
// DAgger model, as every learned competitor may start from an imitation stage of its own
// network and then gets CSASR's 600,000 env steps (the fair-competitors protocol).
//
// N environments on random train starts, k-step returns. Each update rolls every
// environment k steps with the current weights (the action sampled from the head's
// softmax), bootstraps from the critic's value of the state reached, and takes one
// optimiser step on the A2C loss (paper Eq. 4-7, train/a2c_loss.h) summed over the
// environments in their order: the same bytes on any number of threads. The network has
// no recurrent state (its map is its memory), so an update's gradient needs only the
// inputs it stored. The first `value_warmup_updates` fit the critic's output alone (the
// imitation stage never trained it), as CSASR's A2C does.
//
// Checkpoints (<out>.ckpt, every checkpoint_every updates and at least every
// checkpoint_seconds) hold the weights, the optimiser, the counters and every environment's
// episode so far and stream; --resume replays the episodes and gives the uninterrupted
// run's bytes.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"
#include "src/plan/cmp_policy.h"
#include "train/optimizer.h"
#include "train/planner_config.h"

namespace aos::train {

struct CmpA2cConfig {
  int envs = 16;
  int rollout = 20;              ///< k of the k-step returns.
  double gamma = 0.95;           ///< CSASR's.
  double entropy = 0.01;         ///< alpha.
  double value = 0.5;            ///< beta.
  std::int64_t env_steps = 600000;
  int value_warmup_updates = 25;
  int checkpoint_every = 50;     ///< Updates between checkpoints.
  OptimizerOptions optimizer = {"adam", 2.5e-4, 0.9, 0.999, 1e-8, 0.5};
};

/// CSASR's training reward (configs/planner.yaml's reward section; tested equal).
RewardConfig cmp_a2c_reward();

struct CmpA2cOptions {
  int threads = 2;
  std::uint64_t seed = 0;
  std::string checkpoint;  ///< Empty: none.
  bool resume = false;
  double checkpoint_seconds = 300.0;  ///< Wall time between checkpoints at most.
  std::string detector_model_hash;    ///< Recorded in the checkpoint, checked on resume.
  std::function<void(const std::string&)> log;
};

/// Trains `init` (a DAgger model) on `train` (train-split samples). Returns the model with
/// its parameters and the env steps taken.
plan::CmpModel train_cmp_a2c(const CmpA2cConfig& config, const plan::CmpModel& init,
                             std::shared_ptr<const detect::DetectorModel> detector,
                             const std::vector<benchmark::Sample>& train, const CmpA2cOptions& options);

}  // namespace aos::train
