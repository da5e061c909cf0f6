#include "train/search_environment.h"

#include <bit>

#include <algorithm>
#include <cmath>

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/common/stopwatch.h"

namespace aos::train {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

SearchEnvironment::SearchEnvironment(std::shared_ptr<const detect::DetectorModel> detector, RewardConfig reward,
                                     bool stop_action, int encoder_version)
    : reward_(reward),
      stop_action_(stop_action),
      detector_(std::move(detector)),
      encoder_version_(encoder_version),
      feature_count_(plan::encoder_feature_count(encoder_version)) {
  if (plan::is_image_encoder(encoder_version)) image_.assign(static_cast<size_t>(feature_count_), 0.0f);
}

void SearchEnvironment::observe(const sim::Observation& o, bool same_frame) {
  // A refused action leaves the frame as it was: its analysis and detection stand, only
  // the agent's memory (last action, refused) changes the features.
  observation_ = o;
  const Clock::time_point t0 = Clock::now();
  if (!same_frame) {
    detector_.analyse(o);
    detection_ = detector_.detect_in_analysed(target_);
    // Ground truth for the reward only; the fast IoU agrees with the exact one to 1e-9.
    iou_ = detection_ ? geometry::box_iou_fast(detection_->box, target_box_).iou : 0.0;
    if (reward_.goal != RewardGoal::kSearch) reached_ = view_reaches_target(o);
  }
  const Clock::time_point t1 = Clock::now();
  profile_.detect_seconds += std::chrono::duration<double>(t1 - t0).count();
  if (!image_.empty()) {
    if (!same_frame) plan::encode_image(o, plan::image_encoder_channels(encoder_version_), image_.data());
  } else {
    if (encoder_version_ == 2) memory_.record(o, detection_);  // only version 2 reads the map
    plan::encode_observation(o, detector_, detection_, target_, memory_, encoder_version_, features_);
  }
  profile_.features_seconds += seconds_since(t1);
}

bool SearchEnvironment::view_reaches_target(const sim::Observation& o) const {
  if (reward_.goal == RewardGoal::kViewRegion) {
    // The benchmark's good view (the oracle's goal test, src/benchmark/oracle.h): the agent
    // at the oracle's range from the target's centre, seeing at least view_visible of it
    // (exact visibility).
    const double range = std::hypot(o.pose.x - target_box_.center.x(), o.pose.z - target_box_.center.z());
    return range >= reward_.view_min_range && range <= reward_.view_max_range &&
           views_->visible_fraction(o.pose) >= reward_.view_visible;
  } else {
    const Eigen::Vector3d d = target_box_.center - o.X_WC.translation();
    if (std::hypot(d.x(), d.z()) > reward_.nav_distance) return false;
  }
  const std::uint16_t id = sim::EnvGroundTruth::scene(env_).target_instance;
  const auto ids = sim::EnvGroundTruth::instance_image(env_);
  const auto on_target = std::count(ids.begin(), ids.end(), id);
  return static_cast<double>(on_target) >= reward_.nav_visible * static_cast<double>(ids.size()) && on_target > 0;
}

std::uint64_t target_image_key(const EpisodeStart& start) {
  std::uint64_t key = mix_seed(start.scene.seed, static_cast<std::uint64_t>(start.scene.room));
  for (const double v : {start.start.x, start.start.z, start.start.yaw_deg}) key = mix_seed(key, std::bit_cast<std::uint64_t>(v));
  return mix_seed(key, static_cast<std::uint64_t>(start.start.horizon_deg + 1000));
}

void SearchEnvironment::set_target_images(std::shared_ptr<const std::vector<plan::TargetImage>> images) {
  target_images_ = std::move(images);
}

void SearchEnvironment::reset(const EpisodeStart& start, std::shared_ptr<const sim::Scene> scene) {
  if (scene == nullptr) scene = std::make_shared<const sim::Scene>(sim::generate_scene(start.scene));
  AOS_DEMAND(scene->spec.room == start.scene.room && scene->spec.seed == start.scene.seed &&
             scene->spec.target == start.scene.target);
  const Clock::time_point t0 = Clock::now();
  const sim::Observation o = env_.reset(std::move(scene), start.start);
  profile_.render_seconds += seconds_since(t0);
  target_ = start.scene.target;
  target_input_ = target_images_ == nullptr
                      ? detect::class_index(target_)
                      : plan::pick_target_image(*target_images_, target_, target_image_key(start), start.scene.room);
  target_box_ = sim::EnvGroundTruth::target(env_).box;
  if (reward_.goal == RewardGoal::kViewRegion) {
    views_ = std::make_unique<sim::TargetViews>(sim::EnvGroundTruth::scene(env_), env_.options().camera);
  }
  memory_.begin(env_.pose());
  t_ = 0;
  observe(o, false);
}

SearchStep SearchEnvironment::step(int action) {
  AOS_DEMAND(action >= 0 && action < (stop_action_ ? 9 : 8));
  SearchStep out;
  ++t_;
  out.reward = static_cast<float>(reward_.cost_weight * reward_.step_cost);
  if (action == sim::kActionCount) {  // Stop
    out.done = true;
    out.success = goal_met();
    out.reward += static_cast<float>(out.success ? found_reward() : reward_.wrong_stop);
    return out;
  }
  const Clock::time_point t0 = Clock::now();
  const sim::StepResult r = env_.step(static_cast<sim::Action>(action));
  profile_.render_seconds += seconds_since(t0);
  memory_.last_action = action;
  memory_.last_refused = !r.success;
  out.refused = !r.success;
  observe(r.observation, !r.success);
  if (!stop_action_ && search_is_over()) {
    // The truth rule ends only on a good box; the controller's stop (Algorithm 1) may be
    // wrong, and then earns wrong_stop.
    out.done = true;
    out.success = goal_met();
    out.reward += static_cast<float>(out.success ? found_reward() : reward_.wrong_stop);
  } else if (t_ >= (reward_.timeout_at > 0 ? reward_.timeout_at : reward_.max_steps)) {
    out.done = true;
    out.reward += static_cast<float>(reward_.timeout);
  }
  return out;
}

bool SearchEnvironment::controller_stops() const {
  return detection_ && detection_->confidence > reward_.success_iou;
}

bool SearchEnvironment::search_is_over() const {
  return reward_.end_on == EpisodeEnd::kController ? controller_stops() : goal_met();
}

EpisodeSampler::EpisodeSampler(const std::vector<benchmark::Sample>& train_samples,
                               const std::array<double, 6>& category_weights)
    : samples_(train_samples), by_category_(6) {
  double total = 0.0;
  for (const double w : category_weights) {
    AOS_DEMAND(std::isfinite(w) && w > 0.0);
    total += w;
  }
  if (std::any_of(category_weights.begin(), category_weights.end(),
                  [&](double w) { return w != category_weights[0]; })) {
    double sum = 0.0;
    for (size_t c = 0; c < 6; ++c) cumulative_[c] = (sum += category_weights[c]) / total;
    cumulative_[5] = 1.0;
  }
  for (size_t i = 0; i < samples_.size(); ++i) {
    by_category_[static_cast<size_t>(detect::class_index(samples_[i].target))].push_back(static_cast<int>(i));
  }
  for (size_t c = 0; c < by_category_.size(); ++c) {
    if (by_category_[c].empty()) {
      throw InputError("training samples: no sample of category " +
                       std::string(sim::category_name(sim::target_categories()[c])) +
                       " (the planner trains on all six)");
    }
  }
}

std::pair<EpisodeStart, std::shared_ptr<const sim::Scene>> EpisodeSampler::draw(std::uint64_t seed) const {
  Random rng(mix_seed(seed, 0xE915));
  size_t category = 0;
  if (cumulative_[5] == 0.0) {
    category = static_cast<size_t>(rng.index(6));
  } else {
    const double u = rng.uniform();
    while (category < 5 && u >= cumulative_[category]) ++category;
  }
  const std::vector<int>& pool = by_category_[category];
  const benchmark::Sample& s = samples_[static_cast<size_t>(pool[static_cast<size_t>(rng.index(static_cast<int>(pool.size())))])];
  EpisodeStart start;
  start.scene = s.scene_spec();
  auto scene = std::make_shared<const sim::Scene>(sim::generate_scene(start.scene));
  const geometry::FreeSpace free_space(scene->room, sim::AgentOptions{}.body);
  start.start = sim::default_start_pose(*scene, free_space, rng.next());
  return {start, std::move(scene)};
}

EpisodeStart begin_training_episode(SearchEnvironment& env, const EpisodeSampler& sampler, Random& rng) {
  EpisodeStart start;
  for (int attempt = 0; attempt < 20; ++attempt) {
    auto [s, scene] = sampler.draw(rng.next());
    env.reset(s, std::move(scene));
    start = s;
    if (!env.search_is_over()) break;
  }
  return start;
}

}  // namespace aos::train
