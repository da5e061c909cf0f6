#pragma once
// Fitting the learned detector and stop controller from rendered, labelled views of the
// train split's rooms (docs/detector.md, "Fitting"), and measuring it on single views.
//
// Stage 1 renders each train sample's views (start, along the oracle path, around the
// oracle's final view, random walks, random free poses), runs the proposals and labels
// every proposal from the instance image: the class of its dominant instance when the
// proposal is pure and covers that instance, "other" otherwise (ambiguous partial covers
// are left out). Stage 2 fits the classifier (class-balanced), stage 3 the six box heads
// (positives of each class). Stage 4 renders the views again, runs the detector for the
// sample's target and labels each detection with its exact IoU; stage 5 fits the
// controller on them, positives (IoU > 0.25) and negatives weighted to balance.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/common/item_journal.h"
#include "src/detect/detector_model.h"
#include "train/detector_config.h"

namespace aos::train {

struct DetectorFitOptions {
  int threads = 2;
  /// progress(stage, done, total) from the calling thread.
  std::function<void(const std::string&, int, int)> progress;
  /// One line of text per finished stage (fit summaries, counts).
  std::function<void(const std::string&)> log;
  /// The fit's checkpoint (rank 0's; nullptr: none), keyed by detector_journal_key: every
  /// sample's views and detections as each is done, and each fit's result. The fits it
  /// holds are not run again, so a resumed fit gives the uninterrupted fit's bytes.
  ItemJournal* journal = nullptr;
};

/// What a fit's journal is made with: the config, the train samples and the searches
/// whose views the controller also sees.
std::string detector_journal_key(const std::vector<benchmark::Sample>& train, const DetectorFitConfig& config);

/// Fits every part. `train` must hold train-split samples only (checked).
/// @throws InputError if a sample is not from the train split or nothing could be fitted.
detect::DetectorModel fit_detector(const std::vector<benchmark::Sample>& train, const DetectorFitConfig& config,
                                   const DetectorFitOptions& options);

/// The detector run at one view of a sample.
struct ViewResult {
  std::string sample_id, difficulty;
  sim::Category target = sim::Category::kBox;
  bool detected = false;
  double iou = 0.0;             ///< Exact IoU of the detection with the target (0 if none).
  double confidence = 0.0;      ///< The controller's output (0 if no detection).
  double probability = 0.0;     ///< p(target) of the detection.
  double distance_m = 0.0;      ///< Horizontal camera-target distance.
  double visible_pixels = 0.0;  ///< The target's pixels in the view.
  int true_class = -1;          ///< Class of the detection's dominant instance (kOtherClass if none is a target).
  double visible_fraction = 0.0;  ///< Exact visible fraction of the target from the view.
  /// Proposal-level confusion counts of the view: [label * kClassCount + argmax class],
  /// labels as in fitting (ambiguous proposals left out).
  std::array<int, detect::kClassCount * detect::kClassCount> confusion{};
};

/// Labels of a frame's proposals from the instance image (LabelConfig), -1 = left out;
/// `instances` receives each proposal's dominant instance id.
std::vector<int> label_proposals(const detect::ProposalGenerator& gen, std::span<const std::uint16_t> instance,
                                 const sim::Scene& scene, const LabelConfig& config, std::vector<std::uint16_t>* instances);

/// The detector at each sample's oracle final pose (the replayed oracle actions).
std::vector<ViewResult> evaluate_at_oracle_views(const detect::DetectorModel& model,
                                                 const std::vector<benchmark::Sample>& samples, int threads,
                                                 const std::function<void(int, int)>& progress = {});

}  // namespace aos::train
