#pragma once
// Training the DNN-RL baseline (src/plan/dnn_rl_policy.h; docs/baselines.md, "dnn-rl"):
//
//  1. Labels. Walks on train rooms (random starts, as the planner's training draws them);
//     at every state the eight actions are looked ahead: the pose each leads to (the true
//     free space decides a move, as the simulator would), rendered and run through the
//     learned detector; an action's label is the gain in the detector's confidence of the
//     target (the controller's predicted IoU, 0 without a detection), or `refused_gain` for
//     a refused action. The walk takes the best-labelled action with probability
//     `greedy_fraction`, else a random one, so that the states are those of a greedy agent
//     and around it.
//     Every look-ahead also keeps the state it leads to (its observation features, with
//     that action as the last and its refusal), and whether the search would stop there
//     (the controller's confidence above `stop_confidence`, Algorithm 1's stop).
//  2. Fit: fitted Q iteration (Ernst et al. 2005) on the labelled states, the RL of [2] on
//     a fixed set of look-aheads. Iteration k regresses (mean squared error, Adam)
//        y(s, a) = gain(s, a) + gamma * [s'_a does not stop] * max_b Q_{k-1}(s'_a, b)
//     with Q_{k-1} the scorer at the iteration's start: multi-step returns of the
//     confidence gain. gamma = 0 is the one-step gain (the first form of this baseline).
//     Deterministic in the seed whatever the thread count.
//
// Ground truth (free space, through the renderer) makes the labels only; the policy sees
// the agent's features.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/common/item_journal.h"
#include "src/detect/detector.h"
#include "src/detect/detector_model.h"
#include "src/sim/env.h"
#include "src/sim/renderer.h"
#include "src/plan/dnn_rl_policy.h"
#include "train/optimizer.h"

namespace aos::train {

struct DnnRlConfig {
  std::uint64_t seed = 20170529;
  int hidden = 256;
  int episodes = 6850;          ///< Walks labelled (about 66.7k states: 600k env steps).
  int steps = 16;               ///< States per walk (fewer when the search ends first).
  double greedy_fraction = 0.5;
  double refused_gain = -0.05;  ///< A refused move or look gains nothing and costs a step.
  double stop_confidence = 0.25;  ///< A look-ahead above it ends the search (no bootstrap).
  double gamma = 0.8;           ///< The return's discount (0: the one-step gain).
  int iterations = 10;          ///< Fitted Q iterations (targets recomputed at each start).
  int epochs = 4;               ///< Passes over the states per iteration.
  double test_epsilon = 0.05;   ///< The loop breaker at test time (stored in the model).
  int batch = 64;
  OptimizerOptions optimizer = {"adam", 1e-3, 0.9, 0.999, 1e-8, 1.0};

  std::string canonical() const;
  /// What the labels depend on (a label file made with another is refused).
  std::string labels_canonical() const;
  /// States a labelled walk of this config costs in env steps: the step and the eight
  /// look-aheads, each one render and detector analysis.
  static constexpr int kEnvStepsPerState = 1 + 8;
};

/// @throws InputError naming the file and key for unknown keys and bad values.
DnnRlConfig load_dnn_rl_config(const std::filesystem::path& path);
DnnRlConfig parse_dnn_rl_config(const std::string& text, const std::string& source);

/// What an action leads to, looked ahead.
struct NbvOutcome {
  bool refused = false;
  float confidence = 0.0f;  ///< The target's confidence there (0 without a detection).
  plan::EncodedObservation features;  ///< The observation features there (encoder version 1).
};

/// Looks an action ahead from an environment's pose: the pose it leads to in the true free
/// space (a refused action stays), rendered and run through the learned detector. What
/// stepping the environment with that action would give, without stepping it.
class NbvLookAhead {
 public:
  explicit NbvLookAhead(std::shared_ptr<const detect::DetectorModel> model);
  ~NbvLookAhead();
  /// `memory` is the agent's before the action (its start anchors the pose features).
  const NbvOutcome& look(const sim::Env& env, const plan::AgentMemory& memory, sim::Action action,
                         sim::Category target);

 private:
  detect::ObjectDetector detector_;
  std::shared_ptr<const sim::Scene> scene_;
  std::unique_ptr<sim::Renderer> renderer_;
  sim::Frame frame_;
  plan::AgentMemory memory_;
  NbvOutcome outcome_;
};

/// One labelled state: the scorer's input column, the eight gains and where each action
/// leads (the scorer's input there, and 1 where the search goes on, 0 where it stops).
struct NbvSample {
  Eigen::VectorXf input;
  Eigen::Matrix<float, 8, 1> gains;
  Eigen::MatrixXf next;                 ///< inputs x 8
  Eigen::Matrix<float, 8, 1> goes_on;
};

/// The labels as a file (a FloatArrayFile with magic "AOSNBL01", docs/formats.md), so
/// that fits of several gammas share one labelling. The header names the labels' config
/// and the detector; reading refuses another.
inline constexpr std::string_view kNbvLabelMagic = "AOSNBL01";
void save_nbv_labels(const std::filesystem::path& path, const std::vector<NbvSample>& samples,
                     const std::string& labels_hash, const std::string& detector_hash);
/// @throws InputError "PATH: problem" for a damaged file or one of other labels.
std::vector<NbvSample> load_nbv_labels(const std::filesystem::path& path, const std::string& labels_hash,
                                       const std::string& detector_hash);

/// Step 1 on train samples; deterministic in config.seed, in walk order. `log` gets a
/// progress line (walks, rate, ETA) every 2 % of the walks. With a journal (rank 0's), each
/// walk is journaled as it is done and the walks it holds are not walked again (the run's
/// checkpoint, `<out>.ckpt`, keyed by nbv_journal_key); SIGTERM ends the labelling with
/// StopRequested once the walks in progress are journaled.
std::vector<NbvSample> label_next_best_views(const DnnRlConfig& config,
                                             std::shared_ptr<const detect::DetectorModel> detector,
                                             const std::vector<benchmark::Sample>& train, int threads,
                                             const std::function<void(const std::string&)>& log = {},
                                             ItemJournal* journal = nullptr);

/// What the walks' journal is made with: the labelling settings and the detector.
std::string nbv_journal_key(const DnnRlConfig& config, const std::string& detector_hash);

/// Step 2; `log` gets one line per epoch (mean squared error against that iteration's
/// targets).
plan::NbvModel fit_next_best_view(const DnnRlConfig& config, const std::vector<NbvSample>& samples,
                                  const std::function<void(const std::string&)>& log);

}  // namespace aos::train
