#pragma once
// The detector at range (aos_fit_detector --evaluate --views range; docs/detector.md,
// "The detector at range"): what can be found from where. For every sample of a split it
// renders views away from the oracle's final one and records, per view, the target's
// horizontal distance and exact visible fraction, whether a proposal of the target's class
// overlaps the target ("seen") and the detection's exact IoU (recall@0.25).
//
// Views per sample, each from the sample's own seeded generator:
//   path    every pose of the oracle's path, the start and the final pose included
//   walk    every pose of `walks` random walks of `walk_steps` actions from the start
//   facing  `facing` free poses drawn uniformly over the room, turned to the target (yaw
//           snapped to 45 deg, the horizon that best centres it): every distance, mostly
//           in view

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"

namespace aos::train {

struct RangeViewOptions {
  int walks = 2;
  int walk_steps = 12;
  int facing = 6;
  std::uint64_t seed = 20260117;
};

enum class RangeViewSource : std::uint8_t { kPath, kWalk, kFacing };

struct RangeView {
  int sample = 0;  ///< Index into the evaluated samples.
  sim::Category target = sim::Category::kBox;
  RangeViewSource source = RangeViewSource::kPath;
  float distance_m = 0.0f;        ///< Horizontal camera-to-target-centre distance.
  float visible_fraction = 0.0f;  ///< Exact (sim::TargetViews).
  /// Why a view fails, stage by stage: a proposal is the target (labelled as in fitting:
  /// purity >= 0.7 and coverage >= 0.6 of the target's visible pixels), and that proposal's
  /// most likely class is the target's.
  bool segmented = false, classified = false;
  bool seen = false;      ///< A proposal whose most likely class is the target's has a box overlapping it (IoU > 0).
  bool detected = false;  ///< The detector returned a box for the target.
  float iou = 0.0f;       ///< Exact IoU of that box with the target (0 without one).
};

/// Renders and scores every view of every sample on `threads` workers; the result does not
/// depend on `threads` (per-sample generators and slots). progress(done, total) in samples.
std::vector<RangeView> evaluate_range_views(const detect::DetectorModel& model,
                                            const std::vector<benchmark::Sample>& samples,
                                            const RangeViewOptions& options, int threads,
                                            const std::function<void(int, int)>& progress = {});

/// Distance bins of the report: [0,1), [1,2), [2,3), [3,4), [4,5), [5, inf) m.
inline constexpr std::array<double, 7> kRangeDistanceEdges = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 1e9};
/// Visible-fraction classes: none (0), a little (0, 0.5), at least half [0.5, 1].
enum class VisibleClass : std::uint8_t { kNone, kPartly, kHalf };
VisibleClass visible_class(float fraction);

/// Counts of one cell of the report (a category or all, a visible class, a distance bin).
struct RangeCell {
  int views = 0, segmented = 0, classified = 0, seen = 0, detected_overlapping = 0, recalled = 0;
  double iou_sum = 0.0;
};

struct RangeReport {
  /// [category index 0-5, 6 = all][visible class][distance bin].
  std::array<std::array<std::array<RangeCell, kRangeDistanceEdges.size() - 1>, 3>, 7> cells{};
  /// Views whose target is not visible at all that still got a detection (of anything).
  int absent_views = 0, absent_detections = 0;
  int samples = 0, views = 0;
};
RangeReport summarise_range(const std::vector<RangeView>& views, int samples);

/// Markdown: per category, seen % and recall@0.25 % by distance when at least half the
/// target is visible, then all categories for each visible class, then the failure stages
/// (segmented, classified, seen, recalled) per category at 2-3 m with half visible.
std::string range_table(const RangeReport& r);
/// The JSON report (docs/formats.md, "Detector range report").
std::string range_json(const RangeReport& r, const RangeViewOptions& options, const std::string& split,
                       const std::string& model_path);

}  // namespace aos::train
