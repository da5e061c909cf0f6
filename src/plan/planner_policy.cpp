#include "src/plan/planner_policy.h"

#include <cmath>

#include "src/common/error.h"

namespace aos::plan {

int choose_action(const float* logits, int n, double u, bool greedy, double temperature) {
  AOS_DEMAND(n >= 1);
  AOS_DEMAND(temperature > 0.0);
  int best = 0;
  for (int a = 1; a < n; ++a) {
    if (logits[a] > logits[best]) best = a;
  }
  if (greedy) return best;
  double total = 0.0;
  double p[16];
  AOS_DEMAND(n <= 16);
  const double inverse = 1.0 / temperature;  // 1 for temperature 1: the same bits as without
  for (int a = 0; a < n; ++a) total += (p[a] = std::exp(static_cast<double>(logits[a] - logits[best]) * inverse));
  double target = u * total;
  for (int a = 0; a < n; ++a) {
    if (target < p[a]) return a;
    target -= p[a];
  }
  return n - 1;
}

PlannerPolicy::PlannerPolicy(std::shared_ptr<const PlannerModel> planner,
                             std::shared_ptr<const detect::DetectorModel> detector, ActionChoice choice)
    : PlannerPolicy(std::move(planner), std::make_shared<detect::ObjectDetector>(std::move(detector)), choice) {}

PlannerPolicy::PlannerPolicy(std::shared_ptr<const PlannerModel> planner, std::shared_ptr<detect::ObjectDetector> shared,
                             ActionChoice choice)
    : planner_(std::move(planner)), detector_(std::move(shared)), choice_(choice), network_(planner_->shape, 1, 1) {
  AOS_DEMAND(choice_.temperature > 0.0);
  AOS_DEMAND(static_cast<int>(planner_->parameters.size()) == network_.parameter_count());
  h_ = Eigen::MatrixXf::Zero(planner_->shape.hidden, 1);
  c_ = Eigen::MatrixXf::Zero(planner_->shape.hidden, 1);
  if (is_image_encoder(planner_->encoder_version)) image_.assign(static_cast<size_t>(planner_->shape.features), 0.0f);
}

void PlannerPolicy::begin_episode(const std::string&, std::uint64_t seed) {
  rng_ = Random(mix_seed(seed, 0x91A4));
  episode_key_ = seed;
  target_index_ = -1;
  h_.setZero();
  c_.setZero();
  memory_.begin(sim::AgentPose{});
  decided_t_ = -1;
  detector_->forget();
}

int PlannerPolicy::decide(const sim::Observation& o, sim::Category target, int t) {
  if (decided_t_ == t) return decided_action_;
  note_step(memory_, last_pose_, o.pose, t);
  detector_->analyse_once(o);
  const std::optional<detect::Detection> detection = detector_->detect_in_analysed(target);
  const int version = planner_->encoder_version;
  if (!image_.empty()) {
    encode_image(o, image_encoder_channels(version), image_.data());
  } else {
    if (version == 2) memory_.record(o, detection);  // only version 2 reads the map
    encode_observation(o, *detector_, detection, target, memory_, version, features_);
  }
  // TD-RL is shown one of its target images of the category (train rooms only), chosen
  // once an episode; the others read the target's class.
  if (target_index_ < 0) {
    target_index_ = planner_->shape.target_images ? pick_target_image(planner_->target_images, target, episode_key_)
                                                  : detect::class_index(target);
  }
  const int target_index = target_index_;
  const int time = std::min(t - 1, planner_->shape.max_steps - 1);
  const std::uint8_t reset = 0;
  network_.begin_segment(h_, c_);
  const Eigen::Map<const Eigen::VectorXf> x(image_.empty() ? features_.data() : image_.data(), planner_->shape.features);
  network_.forward_step(planner_->parameters.data(), 0, x, &target_index, &time, &reset);
  h_ = network_.h(0);
  c_ = network_.c(0);
  decided_t_ = t;
  decided_action_ = choose_action(network_.logits(0).data(), planner_->shape.actions, rng_.uniform(),
                                  choice_.greedy, choice_.temperature);
  return decided_action_;
}

bool PlannerPolicy::stop(const sim::Observation& o, sim::Category target, int t) {
  if (!planner_->stop_action) return false;
  return decide(o, target, t) == sim::kActionCount;
}

sim::Action PlannerPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  int a = decide(o, target, t);
  // A Stop the runner did not act on (it asks stop() first) cannot be taken: the policy's
  // best moving action instead.
  if (a == sim::kActionCount) {
    a = choose_action(network_.logits(0).data(), sim::kActionCount, 0.0, true);
  }
  memory_.last_action = a;
  return static_cast<sim::Action>(a);
}

}  // namespace aos::plan
