#include "src/benchmark/runner.h"

#include "geometry/box_iou.h"
#include "src/common/error.h"
#include "src/common/random.h"
#include "src/sim/target_view.h"

namespace aos::benchmark {

EpisodeRecord run_episode(sim::Env& env, const EpisodeSpec& spec, Detector& detector, StopController& stop,
                          Policy& policy, const RunnerOptions& options) {
  AOS_DEMAND(options.max_steps >= 1);
  sim::Observation o = env.reset(spec.scene, spec.start);
  EpisodeRecord record;
  record.sample_id = spec.id;
  record.difficulty = spec.difficulty;
  record.target = std::string(sim::category_name(spec.scene.target));
  record.oracle_length = spec.oracle_length;
  record.target_box = sim::EnvGroundTruth::target(env).box;  // for scoring only
  detector.begin_episode(spec.scene.target);
  policy.begin_episode(spec.id, spec.policy_seed);
  for (int t = 1; t <= options.max_steps; ++t) {
    StepRecord step;
    step.t = t;
    step.prediction = detector.detect(o, spec.scene.target);
    step.confidence = stop.confidence(o, step.prediction);
    if (step.prediction) step.iou = geometry::box_iou_exact(*step.prediction, record.target_box).iou;
    if (step.confidence > options.stop_threshold || policy.stop(o, spec.scene.target, t)) {
      record.steps.push_back(step);
      record.stop_step = t;
      break;
    }
    if (t < options.max_steps) {
      const sim::Action action = policy.act(o, spec.scene.target, t);
      step.action = std::string(sim::action_name(action));
      const sim::StepResult result = env.step(action);
      step.collided = result.collided;
      step.failed = result.failed;
      o = result.observation;
    }
    record.steps.push_back(step);
  }
  return record;
}

namespace {

class RandomPolicy final : public Policy {
 public:
  std::string name() const override { return "random"; }
  void begin_episode(const std::string&, std::uint64_t seed) override { rng_ = Random(mix_seed(seed, 0x4A11D)); }
  sim::Action act(const sim::Observation&, sim::Category, int) override {
    return static_cast<sim::Action>(rng_.index(sim::kActionCount));
  }

 private:
  Random rng_{0};
};

class GtDetector final : public Detector {
 public:
  GtDetector(const sim::Env& env, double min_visible) : env_(env), min_visible_(min_visible) {}
  std::string name() const override { return "gt"; }
  std::optional<geometry::OrientedBox> detect(const sim::Observation& o, sim::Category) override {
    const sim::Scene& scene = sim::EnvGroundTruth::scene(env_);
    const bool same = views_ != nullptr && views_scene_ == &scene && views_spec_.room == scene.spec.room &&
                      views_spec_.seed == scene.spec.seed && views_spec_.target == scene.spec.target;
    if (!same) {  // a new episode's scene: rebuild the ray caster
      views_ = std::make_unique<sim::TargetViews>(scene, o.intrinsics);
      views_scene_ = &scene;
      views_spec_ = scene.spec;
    }
    if (views_->visible_fraction(o.pose) < min_visible_) return std::nullopt;
    return sim::EnvGroundTruth::target(env_).box;
  }

 private:
  const sim::Env& env_;
  double min_visible_;
  const sim::Scene* views_scene_ = nullptr;
  sim::SceneSpec views_spec_;
  std::unique_ptr<sim::TargetViews> views_;
};

class GtStop final : public StopController {
 public:
  explicit GtStop(const sim::Env& env) : env_(env) {}
  std::string name() const override { return "gt"; }
  double confidence(const sim::Observation&, const std::optional<geometry::OrientedBox>& box) override {
    if (!box) return 0.0;
    return geometry::box_iou_exact(*box, sim::EnvGroundTruth::target(env_).box).iou;
  }

 private:
  const sim::Env& env_;
};

class NeverStop final : public StopController {
 public:
  std::string name() const override { return "policy"; }
  double confidence(const sim::Observation&, const std::optional<geometry::OrientedBox>&) override { return 0.0; }
};

}  // namespace

std::unique_ptr<StopController> make_never_stop() { return std::make_unique<NeverStop>(); }
std::unique_ptr<Policy> make_random_policy() { return std::make_unique<RandomPolicy>(); }
std::unique_ptr<Detector> make_gt_detector(const sim::Env& env, double min_visible) {
  return std::make_unique<GtDetector>(env, min_visible);
}
std::unique_ptr<StopController> make_gt_stop(const sim::Env& env) { return std::make_unique<GtStop>(env); }

}  // namespace aos::benchmark
