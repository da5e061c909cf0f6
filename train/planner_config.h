#pragma once

#include <array>
// What aos_train_planner trains and how (configs/planner.yaml; docs/planner.md). Every
// field maps onto one YAML key; unknown keys and bad values are an InputError naming the
// file and the key. Defaults are the paper's values where it gives them.

#include <cstdint>
#include <filesystem>
#include <string>

#include "train/optimizer.h"
#include "src/plan/planner_encoder.h"
#include "src/plan/planner_network.h"

namespace aos::train {

/// What ends a training episode before T_max (without the stop action).
enum class EpisodeEnd {
  /// The paper's training: the detector's box reaches IoU > success_iou with the truth.
  kTruth,
  /// Algorithm 1's test-time rule: the learned controller's predicted IoU exceeds
  /// success_iou (the controller's 0.25); the stop is rewarded like the stop action's.
  kController,
};

/// What a training episode's success is (YAML reward.goal).
enum class RewardGoal {
  /// The paper's active search reward: the learned detector's box at IoU > success_iou.
  kSearch,
  /// The Nav baseline (paper [26], docs/baselines.md): reaching a view of the target, the
  /// camera within nav_distance of its box's centre with at least nav_visible of the
  /// frame's pixels on it, paid nav_reward. The detector plays no part in the reward.
  kNavigation,
  /// The Nav baseline under the fair-competitors protocol: reaching the benchmark's
  /// good-view region of the target (the oracle's goal test: view_min_range..view_max_range
  /// from the target's centre, seeing at least view_visible of it, exact visibility),
  /// paid nav_reward; no IoU term.
  kViewRegion,
};

/// Paper Eq. (1)-(2): R_a = IoU / 0.5 + 0.5 when the learned detector's box has IoU > 0.25
/// (the episode ends), 0 otherwise, -1 when T_max is reached; r = R_a + lambda * R_c.
struct RewardConfig {
  double success_iou = 0.25;
  double cost_weight = 1e-3;  ///< lambda (0: ASR).
  double step_cost = -1.0;    ///< R_c.
  double timeout = -1.0;      ///< R_a at T_max (or timeout_at) without success.
  int max_steps = 100;        ///< T_max (also the time embedding's length).
  /// Episodes end with `timeout` after this many actions when > 0 (a training budget
  /// shorter than T_max, e.g. the evaluation's T = 30); 0: at T_max, the paper's.
  int timeout_at = 0;
  /// With the stop action (NC-CSASR) or end_on controller: R_a of a stop whose box has
  /// IoU <= 0.25.
  double wrong_stop = -1.0;
  EpisodeEnd end_on = EpisodeEnd::kTruth;  ///< YAML reward.end_on: truth | controller.
  RewardGoal goal = RewardGoal::kSearch;   ///< YAML reward.goal: search | navigation.
  double nav_distance = 1.5;  ///< Metres, camera to the target box's centre (AI2-THOR's visibility range).
  double nav_visible = 0.002;  ///< Fraction of the frame's pixels on the target (180 of 300 x 300).
  double nav_reward = 1.0;     ///< R_a of reaching it.
  double view_min_range = 0.5, view_max_range = 2.5;  ///< view_region: the oracle's range to the target.
  double view_visible = 0.4;  ///< view_region: the oracle's visible fraction of the target.
};

struct A2cConfig {
  int envs = 16;              ///< N parallel environments.
  int chunks = 2;             ///< Environment groups run as one task (fixes the bytes).
  int rollout = 20;           ///< k of the k-step returns.
  double gamma = 0.99;
  double entropy = 0.01;      ///< alpha.
  double value = 0.5;         ///< beta.
  bool gae = false;           ///< Generalised advantage estimation instead of k-step returns.
  double gae_lambda = 0.95;
  std::int64_t env_steps = 600'000;  ///< Budget.
  OptimizerOptions optimizer = {"adam", 2.5e-4, 0.9, 0.999, 1e-8, 0.5};
  int checkpoint_every = 50;  ///< Updates between checkpoints (and validation points).
  /// First updates that fit the value head only (the policy gradient is held at zero), so
  /// that a pretrained policy is not steered by an untrained critic.
  int value_warmup_updates = 25;
  int val_episodes = 96;      ///< Val samples scored at every checkpoint (0: none).
  /// Relative frequency of each target category among the training episodes, in the order
  /// of sim::target_categories() (YAML: a map from category name to weight, missing ones
  /// 1). All equal: uniform, the paper's.
  std::array<double, 6> category_weights = {1, 1, 1, 1, 1, 1};
};

/// Behaviour cloning of the A* oracle walking to the Ipopt viewpoints, then DAgger.
struct PretrainConfig {
  int bc_epochs = 6;             ///< Epochs over the expert trajectories.
  int dagger_rounds = 3;
  int dagger_episodes = 480;     ///< Learner roll-outs per round (train samples).
  int dagger_epochs = 3;         ///< Epochs over the aggregate after each round.
  int rollout_max_steps = 40;    ///< Longest DAgger roll-out.
  int batch = 32;                ///< Sequences per gradient step.
  OptimizerOptions optimizer = {"adam", 1e-3, 0.9, 0.999, 1e-8, 1.0};
};

struct PlannerConfig {
  int format_version = 1;
  std::uint64_t seed = 20211020;
  int encoder = plan::kDefaultEncoderVersion;  ///< Observation features (planner_encoder.h): 1 to 4.
  plan::NetworkShape network;  ///< features is set from the encoder.
  /// TD-RL (network.target_images_per_category > 0): the target is given as one of this
  /// many rendered views per category from train rooms, through the observation's branch
  /// (docs/baselines.md); needs the target-free encoder (3). 0: the target's word embedding.
  int target_images_per_category = 0;
  bool stop_action = false;  ///< NC-CSASR: a 9th action "Stop" instead of the controller.
  RewardConfig reward;
  A2cConfig a2c;
  PretrainConfig pretrain;

  /// The network's shape with the encoder's feature count and the action count.
  plan::NetworkShape shape() const;
  /// One line per field, for the config hash.
  std::string canonical() const;
};

/// @throws InputError "PATH: key 'a.b': problem".
PlannerConfig load_planner_config(const std::filesystem::path& path);
PlannerConfig parse_planner_config(const std::string& text, const std::string& source);

}  // namespace aos::train
