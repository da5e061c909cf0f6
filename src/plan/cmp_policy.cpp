#include "src/plan/cmp_policy.h"

#include "src/common/error.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"

namespace aos::plan {

namespace {

bool is_move(sim::Action a) {
  return a == sim::Action::kMoveAhead || a == sim::Action::kMoveBack || a == sim::Action::kMoveLeft ||
         a == sim::Action::kMoveRight;
}

}  // namespace

CmpInputs::CmpInputs(const EgocentricMapOptions& options)
    : map_(options), crop_(static_cast<size_t>(EgocentricMap::kChannels * options.size * options.size), 0.0f) {}

void CmpInputs::begin() {
  map_.reset();
  last_pose_.reset();
  extra_.fill(0.0f);
}

void CmpInputs::observe(const sim::Observation& o, const std::optional<detect::Detection>& detection,
                        std::optional<sim::Action> last_action) {
  map_.integrate(o);
  if (detection) map_.add_detection(detection->box, detection->confidence);
  map_.crop(o.pose, crop_.data());
  extra_.fill(0.0f);
  const int horizon = std::clamp((o.pose.horizon_deg + 30) / 30, 0, 3);  // -30, 0, 30, 60
  extra_[static_cast<size_t>(horizon)] = 1.0f;
  if (detection) extra_[4] = 1.0f, extra_[5] = detection->confidence;
  const bool refused = last_action && is_move(*last_action) && last_pose_ && last_pose_->x == o.pose.x &&
                       last_pose_->z == o.pose.z;
  extra_[6] = refused ? 1.0f : 0.0f;
  last_pose_ = o.pose;
}

ValueIterationShape cmp_shape(int size, int planes, int iterations) {
  ValueIterationShape s;
  s.channels = EgocentricMap::kChannels, s.size = size, s.planes = planes, s.iterations = iterations;
  s.actions = sim::kActionCount, s.extras = kCmpExtras;
  return s;
}

void save_cmp_model(const std::filesystem::path& path, const CmpModel& model) {
  FloatArrayFile f;
  f.header = {{"format_version", 1},
              {"kind", "cmp"},
              {"cell_m", model.map.cell_m},
              {"size", model.shape.size},
              {"planes", model.shape.planes},
              {"iterations", model.shape.iterations},
              {"config_hash", model.config_hash},
              {"detector_model_hash", model.detector_model_hash},
              {"states", model.states}};
  f.arrays.emplace_back("parameters", model.parameters);
  write_float_array_file(path, std::string(kCmpModelMagic), f);
}

CmpModel load_cmp_model(const std::filesystem::path& path) {
  const std::string source = path.string();
  const FloatArrayFile f = read_float_array_file(path, std::string(kCmpModelMagic));
  const HeaderFields h(f.header, source);
  if (h.integer("format_version", 1, 1) != 1) h.fail("format_version", "unknown");
  if (h.text("kind") != "cmp") h.fail("kind", "not a CMP model");
  CmpModel m;
  m.map.cell_m = h.number("cell_m", 0.05, 2.0);
  const int size = static_cast<int>(h.integer("size", 3, 101));
  if (size % 2 == 0) h.fail("size", "must be odd (the agent is the centre cell), got " + std::to_string(size));
  m.map.size = size;
  m.shape = cmp_shape(size, static_cast<int>(h.integer("planes", 1, 64)), static_cast<int>(h.integer("iterations", 0, 200)));
  m.config_hash = h.text("config_hash");
  m.detector_model_hash = h.text("detector_model_hash");
  m.states = h.integer("states", 0, 1LL << 40);
  m.parameters = checked_parameters(f, source, m.shape.parameter_count());
  return m;
}

CmpPolicy::CmpPolicy(std::shared_ptr<const CmpModel> model, std::shared_ptr<detect::ObjectDetector> detector,
                     bool greedy)
    : model_(std::move(model)), detector_(std::move(detector)), greedy_(greedy), inputs_(model_->map),
      network_(model_->shape) {
  AOS_DEMAND(detector_ != nullptr);
  AOS_DEMAND(static_cast<int>(model_->parameters.size()) == model_->shape.parameter_count());
}

void CmpPolicy::begin_episode(const std::string&, std::uint64_t seed) {
  inputs_.begin();
  detector_->forget();
  rng_ = Random(mix_seed(seed, 0xC3B));
  last_action_.reset();
}

sim::Action CmpPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  (void)t;
  detector_->analyse_once(o);
  inputs_.observe(o, detector_->detect_in_analysed(target), last_action_);
  const auto& logits = network_.forward(model_->parameters.data(), inputs_.map().data(), inputs_.extra().data());
  const int a = choose_action(logits.data(), sim::kActionCount, rng_.uniform(), greedy_);
  last_action_ = static_cast<sim::Action>(a);
  return *last_action_;
}

}  // namespace aos::plan
