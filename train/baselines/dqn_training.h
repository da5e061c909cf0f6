#pragma once
// Training the DQN baseline (src/plan/dqn_policy.h; docs/baselines.md, "dqn"): Q-learning
// with experience replay and a target network (Mnih et al. 2015), on Caicedo & Lazebnik's
// reward for active localisation: +1 / -1 / 0 as the learned detector's box gets better /
// worse / stays against the truth (IoU), +success_reward when it passes IoU 0.25 (the
// episode ends, as CSASR's training does), timeout_reward at timeout_at actions.
//
// An iteration steps `envs` environments `steps_per_iteration` steps each with
// epsilon-greedy actions (in parallel, each environment's choices from its own seeded
// stream), adds their transitions to the replay buffer in environment order, then makes
// `updates_per_iteration` minibatch updates (Huber loss on the Bellman target of the
// target network, Adam). The result does not depend on the thread count.
// Checkpoints (`<out>.ckpt`, every `checkpoint_every` env steps and at least every
// checkpoint_seconds) hold the whole state: the networks, the optimiser, the counters, the
// replay buffer and every environment's episode so far and random streams, so that
// `--resume` gives the uninterrupted run's bytes.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"
#include "src/plan/dqn_policy.h"
#include "train/optimizer.h"

namespace aos::train {

struct DqnConfig {
  std::uint64_t seed = 20150501;
  int stack = 3;                     ///< Frames of features in the state.
  int hidden = 256;
  int envs = 16;
  int steps_per_iteration = 4;
  std::int64_t env_steps = 600'000;  ///< CSASR's budget.
  int replay = 50'000;               ///< Transitions kept.
  int warmup = 5'000;                ///< Transitions before the first update.
  int updates_per_iteration = 4;     ///< With 64 new transitions: each is replayed ~4 times.
  int batch = 64;
  double gamma = 0.9;                ///< Caicedo & Lazebnik's.
  double epsilon_start = 1.0, epsilon_end = 0.1;
  double epsilon_decay = 0.5;        ///< Fraction of the budget over which epsilon falls linearly.
  int target_every = 1000;           ///< Updates between copies to the target network.
  double success_reward = 3.0;       ///< Their trigger reward eta.
  double timeout_reward = -3.0;
  int timeout_at = 30;
  double test_epsilon = 0.05;        ///< At evaluation (the DQN protocol).
  std::int64_t checkpoint_every = 50'000;
  OptimizerOptions optimizer = {"adam", 2.5e-4, 0.9, 0.999, 1e-8, 10.0};

  std::string canonical() const;
};

DqnConfig load_dqn_config(const std::filesystem::path& path);
/// @throws InputError naming the file and key.
DqnConfig parse_dqn_config(const std::string& text, const std::string& source);

struct DqnTrainingOptions {
  int threads = 2;
  std::filesystem::path checkpoint;  ///< Empty: none.
  bool resume = false;
  /// Wall time between checkpoints at most (besides those every checkpoint_every steps).
  double checkpoint_seconds = 300.0;
  std::string config_hash, detector_model_hash;
  std::function<void(const std::string&)> log;  ///< Progress lines.
};

/// Trains on the train samples (random starts in their scenes).
plan::DqnModel train_dqn(const DqnConfig& config, std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& train, const DqnTrainingOptions& options);

/// The DQN reward of one step: sign of the IoU's change, plus the terminal rewards.
float dqn_reward(const DqnConfig& config, double iou_before, double iou_after, bool success, bool timed_out);

}  // namespace aos::train
