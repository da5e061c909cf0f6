#include "src/detect/detector.h"

#include <algorithm>
#include <cmath>

#include "src/common/error.h"

namespace aos::detect {

int class_index(sim::Category c) {
  const auto& targets = sim::target_categories();
  for (size_t k = 0; k < targets.size(); ++k) {
    if (targets[k] == c) return static_cast<int>(k);
  }
  return kOtherClass;
}

ObjectDetector::ObjectDetector(std::shared_ptr<const DetectorModel> model)
    : model_(std::move(model)), generator_(model_->proposals) {
  AOS_DEMAND(model_ != nullptr);
}

void ObjectDetector::analyse(const sim::Observation& o) {
  generator_.run(o);
  const auto& props = generator_.proposals();
  features_.resize(props.size());
  probabilities_.resize(props.size() * kClassCount);
  x_.resize(kRegionFeatureCount);
  y_.resize(kClassCount);
  for (size_t k = 0; k < props.size(); ++k) {
    features_[k] = region_features(props[k].stats, generator_.points().camera_W, o.width, o.height);
    for (int i = 0; i < kRegionFeatureCount; ++i) {
      x_(i) = (features_[k][i] - model_->feature_mean(i)) / model_->feature_scale(i);
    }
    model_->classifier.forward(x_, y_, hidden_);
    const float mx = y_.maxCoeff();
    float sum = 0.0f;
    for (int c = 0; c < kClassCount; ++c) sum += (probabilities_[k * kClassCount + c] = std::exp(y_(c) - mx));
    for (int c = 0; c < kClassCount; ++c) probabilities_[k * kClassCount + c] /= sum;
  }
}

RegionFrame ObjectDetector::frame_of(int k) {
  return proposal_frame(generator_, k, pixels_, points_, model_->frame_base_trim);
}

geometry::OrientedBox ObjectDetector::box_of(int k, sim::Category target, const RegionFrame& frame) const {
  const BoxHead& head = model_->box_heads[class_index(target)];
  BoxOutputs out = head.weights * box_inputs(frame, features_[k]);
  if (model_->box_input_version >= 2) out += head.log_weights * box_log_inputs(frame);
  return box_from_outputs(frame, out, head.mean_log_size);
}

Eigen::Matrix<float, kControllerInputCount, 1> ObjectDetector::controller_inputs(int k, sim::Category target,
                                                                                 const RegionFrame& frame,
                                                                                 const geometry::OrientedBox& box) const {
  Eigen::Matrix<float, kControllerInputCount, 1> x;
  int i = 0;
  for (int f = 0; f < kRegionFeatureCount; ++f) x(i++) = (features_[k][f] - model_->feature_mean(f)) / model_->feature_scale(f);
  const BoxInputs b = box_inputs(frame, features_[k]);
  for (int f = 1; f < kBoxInputCount; ++f) x(i++) = b(f);
  const float* p = probabilities(k);
  for (int c = 0; c < kClassCount; ++c) x(i++) = p[c];
  const int t = class_index(target);
  x(i++) = std::log(std::max(1e-6f, p[t]));
  // How much the head completed the visible extents (large: a half-seen object).
  const Eigen::Vector2d gx(box.rotation(0, 0), box.rotation(2, 0));
  const bool x_is_u = std::abs(gx.dot(frame.axis_u)) >= std::abs(gx.dot(frame.axis_w));
  const double su = x_is_u ? box.size.x() : box.size.z(), sw = x_is_u ? box.size.z() : box.size.x();
  x(i++) = static_cast<float>(std::log(su / std::max(0.01, frame.extent_u)));
  x(i++) = static_cast<float>(std::log(sw / std::max(0.01, frame.extent_w)));
  x(i++) = static_cast<float>(std::log(box.size.y() / std::max(0.005, frame.y_max - frame.y_min)));
  for (int c = 0; c < 6; ++c) x(i++) = c == t ? 1.0f : 0.0f;
  AOS_DEMAND(i == kControllerInputCount);
  return x;
}

float ObjectDetector::controller_output(const Eigen::Matrix<float, kControllerInputCount, 1>& inputs) {
  controller_x_ = (inputs - model_->controller_mean).cwiseQuotient(model_->controller_scale);
  Eigen::Matrix<float, 1, 1> y;
  model_->controller.forward(controller_x_, y, controller_hidden_);
  return y(0);
}

std::optional<Detection> ObjectDetector::detect_most_likely(sim::Category target) {
  const int t = class_index(target);
  AOS_DEMAND(t != kOtherClass);
  int best = -1;
  float best_p = -1.0f;
  for (size_t k = 0; k < features_.size(); ++k) {
    const float p = probabilities_[k * kClassCount + t];
    if (p > best_p) best_p = p, best = static_cast<int>(k);
  }
  if (best < 0 || best_p < model_->presence_threshold) return std::nullopt;
  return detection_of(best, target);
}

std::optional<Detection> ObjectDetector::detect_in_analysed(sim::Category target) {
  std::optional<Detection> d = detect_most_likely(target);
  if (!d || model_->selection_within <= 0.0f) return d;
  // Of the proposals nearly as likely as the most likely one, the one with the best
  // predicted IoU: a whole object rather than its part or the part plus its support.
  const int t = class_index(target);
  const float floor = std::max(model_->presence_threshold, model_->selection_within * d->probability);
  for (size_t k = 0; k < features_.size(); ++k) {
    if (static_cast<int>(k) == d->proposal || probabilities_[k * kClassCount + t] < floor) continue;
    Detection other = detection_of(static_cast<int>(k), target);
    if (other.confidence > d->confidence) *d = other;
  }
  return d;
}

Detection ObjectDetector::detection_of(int k, sim::Category target) {
  Detection d;
  d.proposal = k;
  d.probability = probabilities(k)[class_index(target)];
  const RegionFrame frame = frame_of(k);
  d.box = box_of(k, target, frame);
  d.controller_inputs = controller_inputs(k, target, frame, d.box);
  d.confidence = controller_output(d.controller_inputs);
  return d;
}

std::optional<Detection> ObjectDetector::detect(const sim::Observation& o, sim::Category target) {
  analyse(o);
  return detect_in_analysed(target);
}

void ObjectDetector::analyse_once(const sim::Observation& o) {
  const Eigen::Matrix4d X = o.X_WC.matrix();
  if (analysed_ && o.rgb.data() == analysed_rgb_ && o.depth.data() == analysed_depth_ && X == analysed_X_WC_) return;
  analyse(o);
  analysed_ = true;
  analysed_rgb_ = o.rgb.data();
  analysed_depth_ = o.depth.data();
  analysed_X_WC_ = X;
}

namespace {

class LearnedDetector final : public benchmark::Detector {
 public:
  explicit LearnedDetector(std::shared_ptr<ObjectDetector> detector, bool shared)
      : detector_(std::move(detector)), shared_(shared) {}
  std::string name() const override { return "learned"; }
  std::optional<geometry::OrientedBox> detect(const sim::Observation& o, sim::Category target) override {
    if (shared_) {
      detector_->analyse_once(o);
    } else {
      detector_->analyse(o);
    }
    last_ = detector_->detect_in_analysed(target);
    if (!last_) return std::nullopt;
    return last_->box;
  }
  const std::optional<Detection>& last() const { return last_; }

 private:
  std::shared_ptr<ObjectDetector> detector_;
  bool shared_ = false;
  std::optional<Detection> last_;
};

class LearnedStop final : public benchmark::StopController {
 public:
  explicit LearnedStop(const LearnedDetector& detector) : detector_(detector) {}
  std::string name() const override { return "learned"; }
  double confidence(const sim::Observation&, const std::optional<geometry::OrientedBox>& box) override {
    if (!box) return 0.0;
    const auto& last = detector_.last();
    // The controller scores the detection it was trained with: its own detector's last one.
    AOS_DEMAND(last && last->box.center == box->center && last->box.size == box->size);
    return last->confidence;
  }

 private:
  const LearnedDetector& detector_;
};

}  // namespace

LearnedAgentParts make_learned_detector_and_stop(std::shared_ptr<const DetectorModel> model,
                                                 std::shared_ptr<ObjectDetector> shared) {
  const bool is_shared = shared != nullptr;
  if (!shared) shared = std::make_shared<ObjectDetector>(std::move(model));
  auto detector = std::make_unique<LearnedDetector>(std::move(shared), is_shared);
  auto stop = std::make_unique<LearnedStop>(*detector);
  LearnedAgentParts parts;
  parts.detector = std::move(detector);
  parts.stop = std::move(stop);
  return parts;
}

}  // namespace aos::detect
