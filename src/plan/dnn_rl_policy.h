#pragma once
// The DNN-RL baseline (paper [2], Ammirato et al. 2017; `aos_eval --method dnn-rl`,
// docs/baselines.md): next-best-view selection. A network scores each of the eight actions
// by the return in the learned detector's confidence that it brings (trained on rendered
// look-aheads in train rooms by fitted Q iteration, train/baselines/dnn_rl_training.h); at
// test time the agent takes the best-scored action, and with probability test_epsilon
// (the loop breaker, 0.05) a random one, drawn from the episode's seed. Its input is the planner's observation features
// (encoder version 1: what the detector sees in this frame, the last action and whether
// it was refused) and the target category, one-hot. Agent-side only.
//
//   scores = W2 relu(W1 [features; one_hot(target)] + b1) + b2

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "src/benchmark/runner.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/plan/nn_layers.h"
#include "src/plan/planner_encoder.h"

namespace aos::plan {

struct NbvShape {
  int features = 72;  ///< encoder version 1
  int targets = 6;
  int hidden = 256;
  int actions = 8;
  int inputs() const { return features + targets; }
};

/// The scorer's network; templated on the scalar (float to train and act, double for the
/// finite-difference check). Columns are samples. Nothing here allocates after construction
/// for batches up to `max_batch`.
template <typename T>
class NbvNetwork {
 public:
  NbvNetwork(const NbvShape& shape, int max_batch);
  int parameter_count() const { return l2_.offset + l2_.parameter_count(); }
  const NbvShape& shape() const { return shape_; }
  /// Scores of the inputs' columns (inputs() x n, n <= max_batch) in the first n columns
  /// of the result; the activations are kept for backward.
  const nn::Matrix<T>& forward(const T* p, const nn::In<T>& inputs);
  /// Adds d(loss)/d(parameters) into g for d(loss)/d(scores) of the last forward.
  void backward(const T* p, T* g, const nn::In<T>& dscores);

 private:
  NbvShape shape_;
  nn::Linear<T> l1_, l2_;
  nn::Matrix<T> inputs_, hidden_, scores_, dhidden_;
  Eigen::Index last_columns_ = 0;
};

/// Fills column `column` of `inputs` with the features and the target's one-hot.
void nbv_input(const EncodedObservation& features, int feature_count, int target_index, nn::Out<float> inputs,
               int column);

/// A trained scorer: shape, provenance and float32 parameters (a FloatArrayFile with magic
/// "AOSNBV01", docs/formats.md).
struct NbvModel {
  NbvShape shape;
  std::string config_hash;          ///< Of the training config's canonical text.
  std::string detector_model_hash;  ///< Of the detector file it was labelled with.
  std::int64_t states = 0;          ///< Labelled states it was fitted on.
  double gamma = 0.0;               ///< The return's discount it was fitted with.
  double test_epsilon = 0.05;       ///< The loop breaker (format 1 files: 0, greedy).
  std::vector<float> parameters;
};
inline constexpr std::string_view kNbvModelMagic = "AOSNBV01";
void save_nbv_model(const std::filesystem::path& path, const NbvModel& model);
/// @throws InputError "PATH: problem" (a file of another kind is named).
NbvModel load_nbv_model(const std::filesystem::path& path);

class DnnRlPolicy final : public benchmark::Policy {
 public:
  /// Shares the frame analysis with the runner's learned detector.
  DnnRlPolicy(std::shared_ptr<const NbvModel> model, std::shared_ptr<detect::ObjectDetector> detector);
  std::string name() const override { return "dnn-rl"; }
  void begin_episode(const std::string& sample_id, std::uint64_t seed) override;
  sim::Action act(const sim::Observation& o, sim::Category target, int t) override;
  /// The scores of the last act (for tests).
  const nn::Matrix<float>& scores() const { return scores_; }

 private:
  std::shared_ptr<const NbvModel> model_;
  std::shared_ptr<detect::ObjectDetector> detector_;
  NbvNetwork<float> network_;
  nn::Matrix<float> input_, scores_;
  EncodedObservation features_;
  AgentMemory memory_;
  sim::AgentPose last_pose_;
  Random rng_{0};
};

}  // namespace aos::plan
