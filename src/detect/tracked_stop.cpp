#include "src/detect/tracked_stop.h"

#include <algorithm>

#include "src/common/error.h"

namespace aos::detect {

TrackedTarget::TrackedTarget(std::shared_ptr<ObjectDetector> detector, std::shared_ptr<const TrackModel> model)
    : detector_(std::move(detector)), model_(std::move(model)), tracker_(model_->options) {
  AOS_DEMAND(detector_ != nullptr && model_ != nullptr);
  const int n = model_->options.max_candidates;
  candidates_.reserve(static_cast<size_t>(n));
  candidate_points_.resize(static_cast<size_t>(n));
  for (auto& p : candidate_points_) p.reserve(4096);
  ranked_.reserve(1024);
  confidences_.reserve(static_cast<size_t>(model_->options.max_tracks));
}

void TrackedTarget::begin(sim::Category target) {
  AOS_DEMAND(class_index(target) != kOtherClass);
  target_ = target;
  tracker_.reset();
  confidences_.clear();
  best_.reset();
}

void TrackedTarget::update(const sim::Observation& o, int step) {
  // The frame's most likely proposals of the target (at least the presence threshold).
  const int t = class_index(target_);
  const int count = static_cast<int>(detector_->features().size());
  ranked_.clear();
  for (int k = 0; k < count; ++k) {
    if (detector_->probabilities(k)[t] >= detector_->model().presence_threshold) ranked_.push_back(k);
  }
  const size_t keep = std::min(ranked_.size(), static_cast<size_t>(model_->options.max_candidates));
  std::partial_sort(ranked_.begin(), ranked_.begin() + static_cast<std::ptrdiff_t>(keep), ranked_.end(), [&](int a, int b) {
    const float pa = detector_->probabilities(a)[t], pb = detector_->probabilities(b)[t];
    return pa > pb || (pa == pb && a < b);
  });
  candidates_.clear();
  for (size_t i = 0; i < keep; ++i) {
    const Detection d = detector_->detection_of(ranked_[i], target_);
    auto& points = candidate_points_[i];
    points.assign(detector_->last_region_points().begin(), detector_->last_region_points().end());
    candidates_.push_back({d.box, d.probability, d.confidence, points});
  }
  tracker_.update(candidates_, o, step);

  confidences_.clear();
  best_.reset();
  for (int i = 0; i < tracker_.track_count(); ++i) {
    const float c = track_controller_output(*model_, tracker_.features(i, target_), x_, hidden_);
    confidences_.push_back(c);
    if (!best_ || c > best_->confidence) best_ = Best{tracker_.track(i).box, c, i};
  }
}

namespace {

class TrackedDetector final : public benchmark::Detector {
 public:
  TrackedDetector(std::shared_ptr<ObjectDetector> detector, std::shared_ptr<const TrackModel> track, bool shared)
      : target_(std::move(detector), std::move(track)), shared_(shared) {}
  std::string name() const override { return "learned"; }
  void begin_episode(sim::Category target) override {
    target_.begin(target);
    step_ = 0;
  }
  std::optional<geometry::OrientedBox> detect(const sim::Observation& o, sim::Category target) override {
    if (shared_) {
      target_.detector().analyse_once(o);
    } else {
      target_.detector().analyse(o);
    }
    AOS_DEMAND(target == target_.target());  // begin_episode named it
    target_.update(o, ++step_);
    if (!target_.best()) return std::nullopt;
    return target_.best()->box;
  }
  const TrackedTarget& tracked() const { return target_; }

 private:
  TrackedTarget target_;
  bool shared_ = false;
  int step_ = 0;
};

class TrackedStop final : public benchmark::StopController {
 public:
  explicit TrackedStop(const TrackedDetector& detector) : detector_(detector) {}
  std::string name() const override { return "tracked"; }
  double confidence(const sim::Observation&, const std::optional<geometry::OrientedBox>& box) override {
    if (!box) return 0.0;
    const auto& best = detector_.tracked().best();
    // The controller scores the box its own detector reported last.
    AOS_DEMAND(best && best->box.center == box->center && best->box.size == box->size);
    return best->confidence;
  }

 private:
  const TrackedDetector& detector_;
};

}  // namespace

LearnedAgentParts make_tracked_detector_and_stop(std::shared_ptr<const DetectorModel> model,
                                                 std::shared_ptr<const TrackModel> track,
                                                 std::shared_ptr<ObjectDetector> shared) {
  const bool is_shared = shared != nullptr;
  if (!shared) shared = std::make_shared<ObjectDetector>(std::move(model));
  auto detector = std::make_unique<TrackedDetector>(std::move(shared), std::move(track), is_shared);
  auto stop = std::make_unique<TrackedStop>(*detector);
  LearnedAgentParts parts;
  parts.detector = std::move(detector);
  parts.stop = std::move(stop);
  return parts;
}

}  // namespace aos::detect
