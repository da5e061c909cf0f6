#include "src/plan/dnn_rl_policy.h"

#include <cmath>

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
  f.header = {{"format_version", 1},
              {"kind", "dnn-rl"},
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
  if (integer("format_version", 1, 1) != 1) fail("format_version", "unknown");
  NbvModel m;
  m.shape.features = static_cast<int>(integer("features", 72, 72));  // encoder version 1
  m.shape.targets = static_cast<int>(integer("targets", 6, 6));
  m.shape.hidden = static_cast<int>(integer("hidden", 1, 4096));
  m.shape.actions = static_cast<int>(integer("actions", 8, 8));
  m.config_hash = text("config_hash");
  m.detector_model_hash = text("detector_model_hash");
  m.states = integer("states", 0, 1LL << 40);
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

DnnRlPolicy::DnnRlPolicy(std::shared_ptr<const NbvModel> model, std::shared_ptr<detect::ObjectDetector> detector)
    : model_(std::move(model)), detector_(std::move(detector)), network_(model_->shape, 1) {
  AOS_DEMAND(detector_ != nullptr);
  input_.resize(model_->shape.inputs(), 1);
  scores_.resize(model_->shape.actions, 1);
}

void DnnRlPolicy::begin_episode(const std::string&, std::uint64_t) {
  memory_.begin(sim::AgentPose{});
  detector_->forget();
}

sim::Action DnnRlPolicy::act(const sim::Observation& o, sim::Category target, int t) {
  if (t == 1) {
    memory_.begin(o.pose);
  } else {
    // An unchanged pose means the last action was refused (as PlannerPolicy reads it).
    memory_.last_refused = o.pose.x == last_pose_.x && o.pose.z == last_pose_.z &&
                           o.pose.yaw_deg == last_pose_.yaw_deg && o.pose.horizon_deg == last_pose_.horizon_deg;
  }
  last_pose_ = o.pose;
  detector_->analyse_once(o);
  const std::optional<detect::Detection> detection = detector_->detect_in_analysed(target);
  encode_observation(o, *detector_, detection, target, memory_, 1, features_);
  nbv_input(features_, model_->shape.features, detect::class_index(target), input_, 0);
  scores_ = network_.forward(model_->parameters.data(), input_).leftCols(1);
  int best = 0;
  for (int a = 1; a < model_->shape.actions; ++a) {
    if (scores_(a, 0) > scores_(best, 0)) best = a;
  }
  memory_.last_action = best;
  return static_cast<sim::Action>(best);
}

}  // namespace aos::plan
