#include "src/plan/dnn_rl_policy.h"

#include "src/common/error.h"
#include "src/plan/planner_model.h"

namespace aos::plan {

template <typename T>
NbvNetwork<T>::NbvNetwork(const NbvShape& shape, int max_batch) : shape_(shape) {
  AOS_DEMAND(shape.features >= 1 && shape.targets >= 1 && shape.hidden >= 1 && shape.actions >= 1 && max_batch >= 1);
  l1_ = {shape.inputs(), shape.hidden, 0};
  l2_ = {shape.hidden, shape.actions, l1_.parameter_count()};
  inputs_.resize(shape.inputs(), max_batch);
  hidden_.resize(shape.hidden, max_batch);
  scores_.resize(shape.actions, max_batch);
  dhidden_.resize(shape.hidden, max_batch);
}

template <typename T>
const nn::Matrix<T>& NbvNetwork<T>::forward(const T* p, const nn::In<T>& inputs) {
  AOS_DEMAND(inputs.rows() == shape_.inputs() && inputs.cols() <= inputs_.cols());
  const Eigen::Index n = inputs.cols();
  // Column blocks of the buffers sized at construction: nothing is allocated.
  inputs_.leftCols(n) = inputs;
  l1_.forward(p, inputs_.leftCols(n), hidden_.leftCols(n));
  nn::relu_in_place<T>(hidden_.leftCols(n));
  l2_.forward(p, hidden_.leftCols(n), scores_.leftCols(n));
  last_columns_ = n;
  return scores_;
}

template <typename T>
void NbvNetwork<T>::backward(const T* p, T* g, const nn::In<T>& dscores) {
  const Eigen::Index n = last_columns_;
  AOS_DEMAND(dscores.rows() == shape_.actions && dscores.cols() == n);
  nn::Out<T> dh = dhidden_.leftCols(n);
  l2_.backward(p, g, hidden_.leftCols(n), dscores, &dh);
  nn::relu_backward_in_place<T>(hidden_.leftCols(n), dh);
  l1_.backward(p, g, inputs_.leftCols(n), dh, nullptr);
}

template class NbvNetwork<float>;
template class NbvNetwork<double>;

void nbv_input(const EncodedObservation& features, int feature_count, int target_index, nn::Out<float> inputs,
               int column) {
  AOS_DEMAND(inputs.rows() >= feature_count + 6 && target_index >= 0 && target_index < 6);
  inputs.col(column).head(feature_count) = features.head(feature_count);
  inputs.col(column).segment(feature_count, 6).setZero();
  inputs(feature_count + target_index, column) = 1.0f;
}

void save_nbv_model(const std::filesystem::path& path, const NbvModel& model) {
  FloatArrayFile f;
  f.header = {{"format_version", 2},
              {"kind", "dnn-rl"},
              {"gamma", model.gamma},
              {"test_epsilon", model.test_epsilon},
              {"features", model.shape.features},
              {"targets", model.shape.targets},
              {"hidden", model.shape.hidden},
              {"actions", model.shape.actions},
              {"config_hash", model.config_hash},
              {"detector_model_hash", model.detector_model_hash},
              {"states", model.states}};
  f.arrays.emplace_back("parameters", model.parameters);
  write_float_array_file(path, std::string(kNbvModelMagic), f);
}

NbvModel load_nbv_model(const std::filesystem::path& path) {
  const std::string source = path.string();
  const FloatArrayFile f = read_float_array_file(path, std::string(kNbvModelMagic));
  const HeaderFields h(f.header, source);
  const long long format = h.integer("format_version", 1, 2);
  NbvModel m;
  // Format 1 (the first, one-step form) had neither: greedy, gamma 0.
  m.gamma = format >= 2 ? h.number("gamma", 0.0, 1.0) : 0.0;
  m.test_epsilon = format >= 2 ? h.number("test_epsilon", 0.0, 1.0) : 0.0;
  m.shape.features = static_cast<int>(h.integer("features", 72, 72));  // encoder version 1
  m.shape.targets = static_cast<int>(h.integer("targets", 6, 6));
  m.shape.hidden = static_cast<int>(h.integer("hidden", 1, 4096));
  m.shape.actions = static_cast<int>(h.integer("actions", 8, 8));
  m.config_hash = h.text("config_hash");
  m.detector_model_hash = h.text("detector_model_hash");
  m.states = h.integer("states", 0, 1LL << 40);
  m.parameters = checked_parameters(f, source, NbvNetwork<float>(m.shape, 1).parameter_count());
  return m;
}

DnnRlPolicy::DnnRlPolicy(std::shared_ptr<const NbvModel> model, std::shared_ptr<detect::ObjectDetector> detector)
    : model_(std::move(model)), detector_(std::move(detector)), network_(model_->shape, 1) {
  AOS_DEMAND(detector_ != nullptr);
  input_.resize(model_->shape.inputs(), 1);
  scores_.resize(model_->shape.actions, 1);
}

void DnnRlPolicy::begin_episode(const std::string&, std::uint64_t seed) {
  memory_.begin(sim::AgentPose{});
  detector_->forget();
  rng_ = Random(mix_seed(seed, 0xB4EA));
}

sim::Action DnnRlPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  note_step(memory_, last_pose_, o.pose, t);
  detector_->analyse_once(o);
  const std::optional<detect::Detection> detection = detector_->detect_in_analysed(target);
  encode_observation(o, *detector_, detection, target, memory_, 1, features_);
  nbv_input(features_, model_->shape.features, detect::class_index(target), input_, 0);
  scores_ = network_.forward(model_->parameters.data(), input_).leftCols(1);
  int best = 0;
  for (int a = 1; a < model_->shape.actions; ++a) {
    if (scores_(a, 0) > scores_(best, 0)) best = a;
  }
  // The loop breaker: where no action's score leads anywhere new, greedy choices cycle
  // (LookDown, LookUp, ...); a random action now and then leaves the cycle.
  const double u = rng_.uniform();
  const int random = rng_.index(model_->shape.actions);  // drawn every step: the stream does not depend on u
  const int action = u < model_->test_epsilon ? random : best;
  memory_.last_action = action;
  return static_cast<sim::Action>(action);
}

}  // namespace aos::plan
