#include "src/plan/dqn_policy.h"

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
  const HeaderFields h(f.header, source);
  h.integer("format_version", 1, 1);
  DqnModel m;
  m.stack = static_cast<int>(h.integer("stack", 1, 64));
  m.shape = dqn_shape(m.stack, static_cast<int>(h.integer("hidden", 1, 4096)));
  h.integer("actions", 8, 8);
  m.test_epsilon = h.number("test_epsilon", 0.0, 1.0);
  m.config_hash = h.text("config_hash");
  m.detector_model_hash = h.text("detector_model_hash");
  m.env_steps = h.integer("env_steps", 0, 1LL << 40);
  m.parameters = checked_parameters(f, source, NbvNetwork<float>(m.shape, 1).parameter_count());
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
  note_step(memory_, last_pose_, o.pose, t);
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
