#pragma once
// The learned planner at inference: a benchmark::Policy over a trained PlannerModel
// (docs/planner.md). Per step it runs the learned detector's analysis of the frame, the
// observation features, one LSTM step and draws the action from the policy (a_t ~ pi, as
// the paper's Algorithm 1) or takes its most likely action (greedy). Agent-side only.

#include <memory>
#include <optional>

#include "src/benchmark/runner.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"
#include "src/plan/planner_model.h"

namespace aos::plan {

/// The index drawn from softmax(logits[0..n) / temperature) with u in [0, 1), or the
/// largest logit (lowest index on ties) when `greedy`. Temperature 1 is the policy itself
/// (a ~ pi); below 1 it leans towards the most likely action.
int choose_action(const float* logits, int n, double u, bool greedy, double temperature = 1.0);

/// How PlannerPolicy picks its action from the logits (choose_action).
struct ActionChoice {
  bool greedy = false;       ///< The most likely action instead of a draw.
  double temperature = 1.0;  ///< A draw from softmax(logits / temperature); 1: a ~ pi.
};

class PlannerPolicy final : public benchmark::Policy {
 public:
  PlannerPolicy(std::shared_ptr<const PlannerModel> planner, std::shared_ptr<const detect::DetectorModel> detector,
                ActionChoice choice = {});
  /// Sharing the frame analysis with the runner's learned detector (made with the same
  /// object by make_learned_detector_and_stop): each frame is analysed once.
  PlannerPolicy(std::shared_ptr<const PlannerModel> planner, std::shared_ptr<detect::ObjectDetector> shared,
                ActionChoice choice = {});

  std::string name() const override { return "learned"; }
  void begin_episode(const std::string& sample_id, std::uint64_t seed) override;
  sim::Action act(const sim::Observation& o, sim::Category target, int t) override;
  /// With a stop action (NC-CSASR): decides step t and reports whether it is Stop.
  bool stop(const sim::Observation& o, sim::Category target, int t) override;

 private:
  int decide(const sim::Observation& o, sim::Category target, int t);

  std::shared_ptr<const PlannerModel> planner_;
  std::shared_ptr<detect::ObjectDetector> detector_;
  ActionChoice choice_;
  PlannerNetwork<float> network_;
  Eigen::MatrixXf h_, c_;
  EncodedObservation features_;
  std::vector<float> image_;  // the CNN encoder's image (encoder versions 5, 6), else empty
  AgentMemory memory_;
  sim::AgentPose last_pose_;
  std::uint64_t episode_key_ = 0;  // picks a TD-RL target image
  int target_index_ = -1;          // the network's target input this episode, -1: not yet
  Random rng_{0};
  int decided_t_ = -1, decided_action_ = 0;
};

}  // namespace aos::plan
