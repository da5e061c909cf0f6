#pragma once
// Algorithm 1 of the paper (docs/benchmark.md, "Episode runner"):
//   for t = 1..T_max: observe; the detector predicts the target's box and the controller
//   its confidence; if confidence > 0.25 (or the policy's own stop action, NC-CSASR) stop;
//   otherwise the policy picks an action and the agent steps.
// Detector, StopController and Policy are interfaces that see only what the agent sees:
// the observation (RGB-D, intrinsics, own pose) and the target category.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "src/benchmark/episode.h"
#include "src/sim/env.h"

namespace aos::benchmark {

class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::string name() const = 0;
  /// Called once per episode before step 1 (a detector that remembers across the steps of
  /// a search, the tracked one, forgets there). The default remembers nothing.
  virtual void begin_episode(sim::Category target) { (void)target; }
  /// The target's predicted box in the world frame, or nullopt if not found.
  virtual std::optional<geometry::OrientedBox> detect(const sim::Observation& o, sim::Category target) = 0;
};

class StopController {
 public:
  virtual ~StopController() = default;
  virtual std::string name() const = 0;
  /// Predicted IoU of `box` with the truth; the runner stops when it exceeds 0.25.
  virtual double confidence(const sim::Observation& o, const std::optional<geometry::OrientedBox>& box) = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  /// Called once per episode before step 1.
  virtual void begin_episode(const std::string& sample_id, std::uint64_t seed) = 0;
  virtual sim::Action act(const sim::Observation& o, sim::Category target, int t) = 0;
  /// For a policy with its own stop action (NC-CSASR): asked at every step before the
  /// controller's verdict; true ends the episode there. The default never stops.
  virtual bool stop(const sim::Observation& o, sim::Category target, int t) {
    (void)o, (void)target, (void)t;
    return false;
  }
};

/// What to run: a scene, a start pose and the labels the metrics need.
struct EpisodeSpec {
  std::string id;
  sim::SceneSpec scene;
  sim::AgentPose start;
  std::string difficulty;
  int oracle_length = 0;
  std::uint64_t policy_seed = 0;
};

struct RunnerOptions {
  int max_steps = 30;  ///< T_max for evaluation (the paper's largest T).
  /// The episode stops when the stop controller's confidence exceeds this (the paper's
  /// 0.25, the success IoU; aos_eval --stop-threshold changes it for the learned controller).
  double stop_threshold = kSuccessIou;
};

/// Runs one episode; the IoU of every step is the exact IoU with the target's box.
EpisodeRecord run_episode(sim::Env& env, const EpisodeSpec& spec, Detector& detector, StopController& stop,
                          Policy& policy, const RunnerOptions& options = {});

// --- Baselines and oracle diagnostics -------------------------------------------------

/// Uniform over the eight actions, seeded per episode.
std::unique_ptr<Policy> make_random_policy();

/// ORACLE DIAGNOSTIC (reads ground truth): the target's true box whenever its visible
/// fraction from the current pose is at least `min_visible`, else nothing.
std::unique_ptr<Detector> make_gt_detector(const sim::Env& env, double min_visible = 0.1);

/// Never stops (confidence 0): with a policy that has its own stop action.
std::unique_ptr<StopController> make_never_stop();

/// ORACLE DIAGNOSTIC (reads ground truth): confidence = the true IoU of the prediction,
/// i.e. stop as soon as IoU > 0.25 (the paper's GT-CSASR setting).
std::unique_ptr<StopController> make_gt_stop(const sim::Env& env);

}  // namespace aos::benchmark
