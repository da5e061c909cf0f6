#pragma once
// The DQN baseline (paper [4], Caicedo & Lazebnik 2015; `aos_eval --method dqn`,
// docs/baselines.md): a Q-network over the eight actions, trained by Q-learning with
// experience replay and a target network (train/baselines/dqn_training.h). Its input is
// the planner's observation features (encoder version 1) of the last `stack` frames
// (zeros before the first) and the target's one-hot; the network is NbvNetwork's
// (one ReLU layer). At test time the agent takes the action of the highest Q, or with
// probability epsilon (0.05, the DQN evaluation protocol) a random one. Agent-side only.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "src/benchmark/runner.h"
#include "src/common/random.h"
#include "src/plan/dnn_rl_policy.h"

namespace aos::plan {

inline constexpr int kDqnFrameFeatures = 72;  // encoder version 1

/// The Q-network's input: `stack` frames of features, then the target's one-hot.
NbvShape dqn_shape(int stack, int hidden);

/// The frames an agent has seen, newest first, as the Q-network's input column.
class FrameStack {
 public:
  explicit FrameStack(int stack);
  void clear();  ///< An episode starts: every frame zero.
  void push(const EncodedObservation& features);
  /// Fills `inputs`' column `column` (stack * 72 features, then the one-hot of `target_index`).
  void input(int target_index, nn::Out<float> inputs, int column) const;
  int stack() const { return stack_; }

 private:
  int stack_;
  Eigen::MatrixXf frames_;  // 72 x stack, column 0 the newest
};

struct DqnModel {
  int stack = 3;
  NbvShape shape;
  double test_epsilon = 0.05;
  std::string config_hash, detector_model_hash;
  std::int64_t env_steps = 0;
  std::vector<float> parameters;
};
inline constexpr std::string_view kDqnModelMagic = "AOSDQN01";
void save_dqn_model(const std::filesystem::path& path, const DqnModel& model);
/// @throws InputError "PATH: problem" (a file of another kind is named).
DqnModel load_dqn_model(const std::filesystem::path& path);

class DqnPolicy final : public benchmark::Policy {
 public:
  /// Shares the frame analysis with the runner's learned detector.
  DqnPolicy(std::shared_ptr<const DqnModel> model, std::shared_ptr<detect::ObjectDetector> detector);
  std::string name() const override { return "dqn"; }
  void begin_episode(const std::string& sample_id, std::uint64_t seed) override;
  sim::Action act(const sim::Observation& o, sim::Category target, int t) override;

 private:
  std::shared_ptr<const DqnModel> model_;
  std::shared_ptr<detect::ObjectDetector> detector_;
  NbvNetwork<float> network_;
  FrameStack frames_;
  nn::Matrix<float> input_;
  EncodedObservation features_;
  AgentMemory memory_;
  sim::AgentPose last_pose_;
  Random rng_{0};
};

}  // namespace aos::plan
