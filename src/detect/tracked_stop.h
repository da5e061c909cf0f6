#pragma once
// The tracked stop (docs/detector.md, "The target track"): the learned detector's frame
// analysis feeds a TargetTracker, and the track model's controller scores every live
// track; the reported box is the best-scored track's fused box and the confidence its
// predicted IoU. Agent-side only, like the detector it reads.

#include <memory>
#include <optional>
#include <vector>

#include "src/detect/detector.h"
#include "src/detect/target_track.h"
#include "src/detect/track_model.h"

namespace aos::detect {

class TrackedTarget {
 public:
  TrackedTarget(std::shared_ptr<ObjectDetector> detector, std::shared_ptr<const TrackModel> model);

  /// Forgets the tracks: call at every search's start.
  void begin(sim::Category target);
  /// Reads the frame the detector analysed last (the caller analyses `o` first): its
  /// candidates join the tracks, and every track is scored. `step` is 1-based.
  void update(const sim::Observation& o, int step);

  struct Best {
    geometry::OrientedBox box;
    float confidence = 0.0f;  ///< The controller's predicted IoU of the box.
    int track = -1;           ///< Index into tracker().
  };
  /// The best-scored track after the last update; nullopt without a track.
  const std::optional<Best>& best() const { return best_; }
  /// Each live track's predicted IoU after the last update (tracker order).
  const std::vector<float>& confidences() const { return confidences_; }
  sim::Category target() const { return target_; }
  const TargetTracker& tracker() const { return tracker_; }
  const TrackModel& model() const { return *model_; }
  ObjectDetector& detector() { return *detector_; }

 private:
  std::shared_ptr<ObjectDetector> detector_;
  std::shared_ptr<const TrackModel> model_;
  TargetTracker tracker_;
  sim::Category target_ = sim::Category::kBox;
  std::vector<TrackCandidate> candidates_;
  std::vector<std::vector<Eigen::Vector3f>> candidate_points_;  // one buffer a candidate slot
  std::vector<int> ranked_;
  std::vector<float> confidences_;
  std::optional<Best> best_;
  Eigen::VectorXf x_, hidden_;
};

/// The runner's Detector and StopController on a tracked target: the detector reports the
/// best track's box, the controller its predicted IoU. With `shared`, the frame is analysed
/// through its analyse_once (the planner reads the same analysis).
LearnedAgentParts make_tracked_detector_and_stop(std::shared_ptr<const DetectorModel> model,
                                                 std::shared_ptr<const TrackModel> track,
                                                 std::shared_ptr<ObjectDetector> shared = nullptr);

}  // namespace aos::detect
