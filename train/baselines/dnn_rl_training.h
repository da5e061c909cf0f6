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
//  2. Fit. The scorer regresses the eight labels of each state (mean squared error) with
//     Adam. Deterministic in the seed whatever the thread count.
//
// Ground truth (free space, through the renderer) makes the labels only; the policy sees
// the agent's features.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/sample.h"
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
  int episodes = 2000;          ///< Walks labelled.
  int steps = 16;               ///< States per walk (fewer when the search ends first).
  double greedy_fraction = 0.5;
  double refused_gain = -0.05;  ///< A refused move or look gains nothing and costs a step.
  int epochs = 30;
  int batch = 64;
  OptimizerOptions optimizer = {"adam", 1e-3, 0.9, 0.999, 1e-8, 1.0};

  std::string canonical() const;
};

/// @throws InputError naming the file and key for unknown keys and bad values.
DnnRlConfig load_dnn_rl_config(const std::filesystem::path& path);
DnnRlConfig parse_dnn_rl_config(const std::string& text, const std::string& source);

/// Looks an action ahead from an environment's pose: the pose it leads to in the true free
/// space (refused: nullopt), rendered and run through the learned detector; returns the
/// target's confidence there (0 without a detection). What stepping the environment with
/// that action would give, without stepping it.
class NbvLookAhead {
 public:
  explicit NbvLookAhead(std::shared_ptr<const detect::DetectorModel> model);
  ~NbvLookAhead();
  std::optional<float> confidence_after(const sim::Env& env, sim::Action action, sim::Category target);

 private:
  detect::ObjectDetector detector_;
  std::shared_ptr<const sim::Scene> scene_;
  std::unique_ptr<sim::Renderer> renderer_;
  sim::Frame frame_;
};

/// One labelled state: the scorer's input column and the eight gains.
struct NbvSample {
  Eigen::VectorXf input;
  Eigen::Matrix<float, 8, 1> gains;
};

/// Step 1 on train samples; deterministic in config.seed, in walk order.
std::vector<NbvSample> label_next_best_views(const DnnRlConfig& config,
                                             std::shared_ptr<const detect::DetectorModel> detector,
                                             const std::vector<benchmark::Sample>& train, int threads);

/// Step 2; `log` gets one line per epoch (mean squared error).
plan::NbvModel fit_next_best_view(const DnnRlConfig& config, const std::vector<NbvSample>& samples,
                                  const std::function<void(const std::string&)>& log);

}  // namespace aos::train
