#pragma once
// The learned 3D detector and stop controller at inference (docs/detector.md). They see
// only the observation (RGB-D, intrinsics, the agent's own pose) and the target category.
//
// Per frame: proposals (proposals.h) -> features -> class probabilities (classifier); the
// target's detection is the proposal with the largest p(target), if at least the model's
// presence threshold; its box comes from the category's box head; the controller predicts
// the box's IoU with the truth from the region's features, the box and the class scores.

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "src/benchmark/runner.h"
#include "src/detect/detector_model.h"

namespace aos::detect {

/// Index of a target category in the classifier's output (0..5), or kOtherClass.
int class_index(sim::Category c);

struct Detection {
  geometry::OrientedBox box;
  int proposal = -1;            ///< Index into the frame's proposals.
  float probability = 0.0f;     ///< p(target) of that proposal.
  float confidence = 0.0f;      ///< The controller's predicted IoU.
  Eigen::Matrix<float, kControllerInputCount, 1> controller_inputs;
};

class ObjectDetector {
 public:
  explicit ObjectDetector(std::shared_ptr<const DetectorModel> model);

  /// Proposals, features and class probabilities of a frame.
  void analyse(const sim::Observation& o);
  /// The target's detection in the analysed frame, with its box and the controller's
  /// confidence, chosen by the model's selection rule (DetectorModel::selection_within);
  /// nullopt when no proposal reaches the presence threshold.
  std::optional<Detection> detect_in_analysed(sim::Category target);
  /// The proposal with the largest p(target), whatever the model's selection rule (the
  /// rows the controller is fitted on); nullopt below the presence threshold.
  std::optional<Detection> detect_most_likely(sim::Category target);
  /// Proposal k as a detection of `target`: its box and the controller's confidence.
  Detection detection_of(int k, sim::Category target);
  /// analyse + detect_in_analysed.
  std::optional<Detection> detect(const sim::Observation& o, sim::Category target);

  /// For one detector shared by several parts of an agent within an episode (the runner's
  /// detector and the planner see the same frame): analyses `o` unless it is the frame
  /// analysed last (same buffers, same camera pose) since the last forget().
  void analyse_once(const sim::Observation& o);
  /// Forgets the last frame (call at every episode start: a new scene reuses the buffers).
  void forget() { analysed_ = false; }

  // For fitting and evaluation: the analysed frame's intermediate results.
  const ProposalGenerator& proposals() const { return generator_; }
  const std::vector<RegionFeatures>& features() const { return features_; }
  /// Class probabilities of proposal k (kClassCount values).
  const float* probabilities(int k) const { return &probabilities_[static_cast<size_t>(k) * kClassCount]; }
  /// The region frame of proposal k (from its pixels' points).
  RegionFrame frame_of(int k);
  /// The points (world frame) the last frame_of (or detection_of) read: at most ~2,000 of
  /// its proposal's pixels, valid until the next call.
  const std::vector<Eigen::Vector3f>& last_region_points() const { return points_; }
  /// The box a category's head predicts for proposal k.
  geometry::OrientedBox box_of(int k, sim::Category target, const RegionFrame& frame) const;
  /// The controller's inputs for a box predicted from proposal k.
  Eigen::Matrix<float, kControllerInputCount, 1> controller_inputs(int k, sim::Category target, const RegionFrame& frame,
                                                                   const geometry::OrientedBox& box) const;
  float controller_output(const Eigen::Matrix<float, kControllerInputCount, 1>& inputs);

  const DetectorModel& model() const { return *model_; }

 private:
  std::shared_ptr<const DetectorModel> model_;
  ProposalGenerator generator_;
  std::vector<RegionFeatures> features_;
  std::vector<float> probabilities_;
  std::vector<int> pixels_;
  std::vector<Eigen::Vector3f> points_;
  Eigen::VectorXf x_, y_, hidden_;                     // classifier
  Eigen::VectorXf controller_x_, controller_hidden_;  // controller
  // analyse_once's key of the last analysed frame.
  bool analysed_ = false;
  const std::uint8_t* analysed_rgb_ = nullptr;
  const float* analysed_depth_ = nullptr;
  Eigen::Matrix4d analysed_X_WC_ = Eigen::Matrix4d::Zero();
};

/// The runner's Detector and StopController backed by one learned model. The stop
/// controller scores the detector's last detection, so the two must be used together
/// (the runner calls detect, then confidence, with the same observation). With `shared`,
/// the detector analyses through that object's analyse_once (see there).
struct LearnedAgentParts {
  std::unique_ptr<benchmark::Detector> detector;
  std::unique_ptr<benchmark::StopController> stop;
};
LearnedAgentParts make_learned_detector_and_stop(std::shared_ptr<const DetectorModel> model,
                                                 std::shared_ptr<ObjectDetector> shared = nullptr);

}  // namespace aos::detect
