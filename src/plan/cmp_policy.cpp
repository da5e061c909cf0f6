#include "src/plan/cmp_policy.h"

#include <algorithm>

#include "src/common/error.h"
#include "src/detect/proposals.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"

namespace aos::plan {

namespace {

bool is_move(sim::Action a) {
  return a == sim::Action::kMoveAhead || a == sim::Action::kMoveBack || a == sim::Action::kMoveLeft ||
         a == sim::Action::kMoveRight;
}

}  // namespace

CmpInputs::CmpInputs(const EgocentricMapOptions& options, const CmpNetworkShape& shape)
    : map_(options), shape_(shape),
      crop_(static_cast<size_t>(EgocentricMap::kChannels * shape.fine_size * shape.fine_size), 0.0f),
      coarse_crop_(static_cast<size_t>(EgocentricMap::kChannels * shape.coarse_size * shape.coarse_size), 0.0f) {
  AOS_DEMAND(shape.channels == EgocentricMap::kChannels && shape.extras == kCmpExtras && shape.scale % 2 == 1);
}

void CmpInputs::begin() {
  map_.reset();
  last_pose_.reset();
  extra_.fill(0.0f);
}

void CmpInputs::observe(const sim::Observation& o, const detect::ObjectDetector& detector,
                        const std::optional<detect::Detection>& detection, sim::Category target,
                        std::optional<sim::Action> last_action) {
  map_.integrate(o);
  if (detection) map_.add_detection(detection->box, detection->confidence);
  goal_ = detect::class_index(target);
  const auto& proposals = detector.proposals().proposals();
  for (size_t k = 0; k < proposals.size(); ++k) {
    const detect::RegionStats& r = proposals[k].stats;
    if (r.x_max < r.x_min) continue;  // no points
    map_.add_evidence(0.5 * (r.x_min + r.x_max), 0.5 * (r.z_min + r.z_max),
                      detector.probabilities(static_cast<int>(k))[goal_]);
  }
  map_.crop(o.pose, crop_.data(), 1, shape_.fine_size);
  map_.crop(o.pose, coarse_crop_.data(), shape_.scale, shape_.coarse_size);
  extra_.fill(0.0f);
  const int horizon = std::clamp((o.pose.horizon_deg + 30) / 30, 0, 3);  // -30, 0, 30, 60
  extra_[static_cast<size_t>(horizon)] = 1.0f;
  if (detection) extra_[4] = 1.0f, extra_[5] = detection->confidence;
  const bool refused = last_action && is_move(*last_action) && last_pose_ && last_pose_->x == o.pose.x &&
                       last_pose_->z == o.pose.z;
  extra_[6] = refused ? 1.0f : 0.0f;
  extra_[7 + static_cast<size_t>(goal_)] = 1.0f;
  last_pose_ = o.pose;
}

CmpNetworkShape cmp_shape(int size, int scale, int planes, int iterations) {
  CmpNetworkShape s;
  s.channels = EgocentricMap::kChannels, s.fine_size = size, s.coarse_size = size, s.scale = scale;
  s.planes = planes, s.iterations = iterations, s.actions = sim::kActionCount, s.extras = kCmpExtras, s.goals = 6;
  return s;
}

void save_cmp_model(const std::filesystem::path& path, const CmpModel& model) {
  FloatArrayFile f;
  f.header = {{"format_version", 2},
              {"kind", "cmp"},
              {"cell_m", model.map.cell_m},
              {"size", model.shape.fine_size},
              {"scale", model.shape.scale},
              {"planes", model.shape.planes},
              {"iterations", model.shape.iterations},
              {"config_hash", model.config_hash},
              {"detector_model_hash", model.detector_model_hash},
              {"states", model.states},
              {"env_steps", model.env_steps}};
  f.arrays.emplace_back("parameters", model.parameters);
  write_float_array_file(path, std::string(kCmpModelMagic), f);
}

CmpModel load_cmp_model(const std::filesystem::path& path) {
  const std::string source = path.string();
  const FloatArrayFile f = read_float_array_file(path, std::string(kCmpModelMagic));
  const HeaderFields h(f.header, source);
  const long long format = h.integer("format_version", 1, 2);
  if (format == 1) {
    h.fail("format_version", "1 is the single-scale CMP that was not told its goal, no longer read: retrain with "
                             "aos_train_baseline --method cmp");
  }
  if (h.text("kind") != "cmp") h.fail("kind", "not a CMP model");
  CmpModel m;
  m.map.cell_m = h.number("cell_m", 0.05, 2.0);
  const int size = static_cast<int>(h.integer("size", 3, 101));
  if (size % 2 == 0) h.fail("size", "must be odd (the agent is the centre cell), got " + std::to_string(size));
  m.map.size = size;
  const int scale = static_cast<int>(h.integer("scale", 1, 15));
  if (scale % 2 == 0) h.fail("scale", "must be odd (a coarse cell is centred on a fine one), got " + std::to_string(scale));
  m.shape = cmp_shape(size, scale, static_cast<int>(h.integer("planes", 1, 64)),
                      static_cast<int>(h.integer("iterations", 0, 200)));
  m.config_hash = h.text("config_hash");
  m.detector_model_hash = h.text("detector_model_hash");
  m.states = h.integer("states", 0, 1LL << 40);
  m.env_steps = h.integer("env_steps", 0, 1LL << 40);
  m.parameters = checked_parameters(f, source, m.shape.parameter_count());
  return m;
}

CmpPolicy::CmpPolicy(std::shared_ptr<const CmpModel> model, std::shared_ptr<detect::ObjectDetector> detector,
                     bool greedy)
    : model_(std::move(model)), detector_(std::move(detector)), greedy_(greedy), inputs_(model_->map, model_->shape),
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
  inputs_.observe(o, *detector_, detector_->detect_in_analysed(target), target, last_action_);
  const auto& logits = network_.forward(model_->parameters.data(), inputs_.map().data(), inputs_.coarse_map().data(),
                                        inputs_.extra().data(), inputs_.goal());
  const int a = choose_action(logits.data(), sim::kActionCount, rng_.uniform(), greedy_);
  last_action_ = static_cast<sim::Action>(a);
  return *last_action_;
}

}  // namespace aos::plan
