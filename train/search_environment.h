#pragma once

#include <array>
#include <chrono>
// One training environment of the planner (docs/planner.md, "Training environment"): the
// simulator, the learned detector run on every frame, the observation features and the
// paper's reward (Eq. 1-2). The reward reads ground truth (the target's box) as the paper's
// training does; the features the planner sees do not.

#include <memory>
#include <optional>

#include "src/benchmark/sample.h"
#include "src/common/random.h"
#include "src/detect/detector.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"
#include "train/planner_config.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"
#include "src/plan/target_images.h"

namespace aos::train {

struct EpisodeStart {
  sim::SceneSpec scene;
  sim::AgentPose start;
};

struct SearchStep {
  float reward = 0.0f;
  bool done = false;
  bool success = false;  ///< Ended with the detector's box at IoU > success_iou.
  bool refused = false;  ///< The action was a refused move or look.
};

class SearchEnvironment {
 public:
  /// `stop_action`: action 8 is "Stop" (NC-CSASR); otherwise the episode ends by
  /// `reward.end_on`: a detection at IoU > success_iou (truth), or the learned
  /// controller's stop (controller; a wrong stop earns reward.wrong_stop). `encoder_version`: the observation features
  /// (planner_encoder.h).
  SearchEnvironment(std::shared_ptr<const detect::DetectorModel> detector, RewardConfig reward, bool stop_action,
                    int encoder_version = plan::kDefaultEncoderVersion);

  /// TD-RL: the target is shown as one of `images` (the model's target images), chosen per
  /// episode by target_image_key among those of another room than the episode's.
  void set_target_images(std::shared_ptr<const std::vector<plan::TargetImage>> images);
  /// What the network's target input is this episode: the target's class index, or with
  /// target images the index of the image shown.
  int target_input() const { return target_input_; }

  /// Starts an episode (a scene built beforehand may be passed to save its generation).
  void reset(const EpisodeStart& start, std::shared_ptr<const sim::Scene> scene = nullptr);
  SearchStep step(int action);

  /// The current observation's features (valid until the next reset or step).
  Eigen::Map<const Eigen::VectorXf> features() const {
    return {image_.empty() ? features_.data() : image_.data(), feature_count_};
  }
  int feature_count() const { return feature_count_; }
  /// The agent's memory of this episode (its start, last action, map).
  const plan::AgentMemory& memory() const { return memory_; }
  int encoder_version() const { return encoder_version_; }
  sim::Category target() const { return target_; }
  int steps_taken() const { return t_; }
  /// Exact IoU of the current detection with the truth (0 without one).
  double current_iou() const { return iou_; }
  /// reward.goal navigation or view_region: the current view reaches the goal.
  bool target_reached() const { return reached_; }
  /// The learned controller's predicted IoU of the current detection (0 without one).
  float detection_confidence() const { return detection_ ? detection_->confidence : 0.0f; }
  /// The learned controller would stop at the current frame (predicted IoU > success_iou).
  bool controller_stops() const;
  /// The current frame would end the episode by the configured rule (reward.end_on; with
  /// the stop action the truth rule: Stop would already succeed): a start for which this
  /// holds needs no search.
  bool search_is_over() const;
  const sim::AgentPose& pose() const { return env_.pose(); }
  const sim::Env& env() const { return env_; }
  /// The current frame (valid until the next reset or step), the detector that analysed
  /// it and the target's detection there: what a policy with its own inputs reads (CMP).
  const sim::Observation& observation() const { return observation_; }

  /// Thread-seconds this environment has spent, by part, for the A2C profile line: the
  /// simulator's step or reset (move, collide, render), the detector (analysis, detection,
  /// the reward's IoU) and the planner's features or image.
  struct Profile {
    double render_seconds = 0.0, detect_seconds = 0.0, features_seconds = 0.0;
  };
  const Profile& profile() const { return profile_; }
  const detect::ObjectDetector& detector() const { return detector_; }
  const std::optional<detect::Detection>& detection() const { return detection_; }
  bool stop_action() const { return stop_action_; }

 private:
  void observe(const sim::Observation& o, bool same_frame);
  bool view_reaches_target(const sim::Observation& o) const;
  /// The training episode's success by reward.goal: the box (IoU > success_iou) or the view.
  bool goal_met() const { return reward_.goal != RewardGoal::kSearch ? reached_ : iou_ > reward_.success_iou; }
  /// R_a of a success (Eq. 1, or nav_reward).
  double found_reward() const { return reward_.goal != RewardGoal::kSearch ? reward_.nav_reward : iou_ / 0.5 + 0.5; }

  RewardConfig reward_;
  bool stop_action_ = false;
  sim::Env env_;
  detect::ObjectDetector detector_;
  sim::Category target_ = sim::Category::kBox;
  geometry::OrientedBox target_box_;
  std::unique_ptr<sim::TargetViews> views_;  // reward.goal view_region: exact visibility of the target
  int encoder_version_ = plan::kDefaultEncoderVersion;
  int feature_count_ = 0;
  std::shared_ptr<const std::vector<plan::TargetImage>> target_images_;
  int target_input_ = 0;
  plan::AgentMemory memory_;
  plan::EncodedObservation features_;
  std::vector<float> image_;  // the CNN encoder's image (encoder versions 5, 6), else empty
  std::optional<detect::Detection> detection_;
  sim::Observation observation_;
  double iou_ = 0.0;
  bool reached_ = false;
  int t_ = 0;
  Profile profile_;
};

/// The key that picks an episode's target image (plan::pick_target_image): its scene and
/// start pose.
std::uint64_t target_image_key(const EpisodeStart& start);

/// Draws training episodes: a category (uniformly, or in proportion to `category_weights`
/// in the order of sim::target_categories()), a train sample of it uniformly (its room and
/// scene), and a fresh free start pose (yaw a multiple of 45 deg, horizon 0 or 30 deg)
/// from `seed`. Equal weights draw exactly as the uniform draw does.
class EpisodeSampler {
 public:
  explicit EpisodeSampler(const std::vector<benchmark::Sample>& train_samples,
                          const std::array<double, 6>& category_weights = {1, 1, 1, 1, 1, 1});
  /// Deterministic in `seed`. Returns the start and its scene.
  std::pair<EpisodeStart, std::shared_ptr<const sim::Scene>> draw(std::uint64_t seed) const;
  /// The world of the samples (they come from one benchmark).
  sim::WorldOptions world() const { return samples_.empty() ? sim::WorldOptions{} : samples_.front().world; }

 private:
  const std::vector<benchmark::Sample>& samples_;
  std::vector<std::vector<int>> by_category_;
  std::array<double, 6> cumulative_{};  // empty (all 0) when the weights are equal
};

/// Resets `env` to episodes drawn from `rng` until one starts where the search is not
/// already over (`search_is_over`; at most 20 draws), so that every episode needs search.
/// Returns the start.
EpisodeStart begin_training_episode(SearchEnvironment& env, const EpisodeSampler& sampler, Random& rng);

}  // namespace aos::train
