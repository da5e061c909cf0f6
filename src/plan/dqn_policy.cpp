#include "src/plan/dqn_policy.h"

#include <cmath>

#include "src/common/error.h"
#include "src/plan/planner_model.h"

namespace aos::plan {

NbvShape dqn_shape(int stack, int hidden) { return NbvShape{stack * kDqnFrameFeatures, 6, hidden, 8}; }

FrameStack::FrameStack(int stack) : stack_(stack), frames_(Eigen::MatrixXf::Zero(kDqnFrameFeatures, stack)) {
  AOS_DEMAND(stack >= 1);
}

void FrameStack::clear() { frames_.setZero(); }

void FrameStack::push(const EncodedObservation& features) {
  for (int k = stack_ - 1; k > 0; --k) frames_.col(k) = frames_.col(k - 1);
  frames_.col(0) = features.head(kDqnFrameFeatures);
}

void FrameStack::input(int target_index, nn::Out<float> inputs, int column) const {
  const int n = kDqnFrameFeatures * stack_;
  AOS_DEMAND(inputs.rows() == n + 6 && target_index >= 0 && target_index < 6);
  for (int k = 0; k < stack_; ++k) inputs.col(column).segment(k * kDqnFrameFeatures, kDqnFrameFeatures) = frames_.col(k);
  inputs.col(column).tail(6).setZero();
  inputs(n + target_index, column) = 1.0f;
}

void save_dqn_model(const std::filesystem::path& path, const DqnModel& model) {
  FloatArrayFile f;
  f.header = {{"format_version", 1},
              {"kind", "dqn"},
              {"stack", model.stack},
              {"hidden", model.shape.hidden},
              {"actions", model.shape.actions},
              {"test_epsilon", model.test_epsilon},
              {"config_hash", model.config_hash},
              {"detector_model_hash", model.detector_model_hash},
              {"env_steps", model.env_steps}};
  f.arrays.emplace_back("parameters", model.parameters);
  write_float_array_file(path, std::string(kDqnModelMagic), f);
}

DqnModel load_dqn_model(const std::filesystem::path& path) {
  const std::string source = path.string();
  const FloatArrayFile f = read_float_array_file(path, std::string(kDqnModelMagic));
  auto fail = [&](const std::string& field, const std::string& problem) {
    throw InputError(source + ": field '" + field + "': " + problem);
  };
  const nlohmann::json& h = f.header;
  auto integer = [&](const std::string& field, long long lo, long long hi) {
    if (!h.contains(field) || !h[field].is_number_integer()) fail(field, "missing or not an integer");
    const long long v = h[field].get<long long>();
    if (v < lo || v > hi) fail(field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
    return v;
  };
  auto text = [&](const std::string& field) {
    if (!h.contains(field) || !h[field].is_string()) fail(field, "missing or not a string");
    return h[field].get<std::string>();
  };
  integer("format_version", 1, 1);
  DqnModel m;
  m.stack = static_cast<int>(integer("stack", 1, 64));
  m.shape = dqn_shape(m.stack, static_cast<int>(integer("hidden", 1, 4096)));
  integer("actions", 8, 8);
  if (!h.contains("test_epsilon") || !h["test_epsilon"].is_number()) fail("test_epsilon", "missing or not a number");
  m.test_epsilon = h["test_epsilon"].get<double>();
  if (!(m.test_epsilon >= 0.0 && m.test_epsilon <= 1.0)) fail("test_epsilon", "must be in [0, 1]");
  m.config_hash = text("config_hash");
  m.detector_model_hash = text("detector_model_hash");
  m.env_steps = integer("env_steps", 0, 1LL << 40);
  m.parameters = f.array("parameters", source);
  const int needed = NbvNetwork<float>(m.shape, 1).parameter_count();
  if (static_cast<int>(m.parameters.size()) != needed) {
    throw InputError(source + ": array 'parameters': " + std::to_string(m.parameters.size()) +
                     " values, the network's shape needs " + std::to_string(needed));
  }
  for (const float v : m.parameters) {
    if (!std::isfinite(v)) throw InputError(source + ": array 'parameters' holds a non-finite value");
  }
  return m;
}

DqnPolicy::DqnPolicy(std::shared_ptr<const DqnModel> model, std::shared_ptr<detect::ObjectDetector> detector)
    : model_(std::move(model)), detector_(std::move(detector)), network_(model_->shape, 1), frames_(model_->stack) {
  AOS_DEMAND(detector_ != nullptr);
  input_.resize(model_->shape.inputs(), 1);
}

void DqnPolicy::begin_episode(const std::string&, std::uint64_t seed) {
  rng_ = Random(mix_seed(seed, 0xD0A4));
  frames_.clear();
  memory_.begin(sim::AgentPose{});
  detector_->forget();
}

sim::Action DqnPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  if (t == 1) {
    memory_.begin(o.pose);
  } else {
    memory_.last_refused = o.pose.x == last_pose_.x && o.pose.z == last_pose_.z &&
                           o.pose.yaw_deg == last_pose_.yaw_deg && o.pose.horizon_deg == last_pose_.horizon_deg;
  }
  last_pose_ = o.pose;
  detector_->analyse_once(o);
  const std::optional<detect::Detection> detection = detector_->detect_in_analysed(target);
  encode_observation(o, *detector_, detection, target, memory_, 1, features_);
  frames_.push(features_);
  frames_.input(detect::class_index(target), input_, 0);
  const auto& q = network_.forward(model_->parameters.data(), input_);
  int best = 0;
  for (int a = 1; a < model_->shape.actions; ++a) {
    if (q(a, 0) > q(best, 0)) best = a;
  }
  const double u = rng_.uniform();
  const int random = rng_.index(model_->shape.actions);  // drawn every step: the stream does not depend on u
  const int action = u < model_->test_epsilon ? random : best;
  memory_.last_action = action;
  return static_cast<sim::Action>(action);
}

}  // namespace aos::plan
