#pragma once
// What aos_fit_detector fits and how (configs/detector.yaml; docs/detector.md). Every field
// maps onto one YAML key; unknown keys and bad values are an InputError naming the file
// and the key.

#include <cstdint>
#include <filesystem>
#include <string>

#include "solvers/detector_fits.h"
#include "src/detect/proposals.h"

namespace aos::train {

/// Views rendered per train sample (the runner shows the detector all of these kinds).
struct ViewConfig {
  bool start = true;          ///< The sample's start pose.
  int oracle_path = 4;        ///< Poses spread along the oracle's path (the last included).
  int viewpoint = 3;          ///< The oracle's final pose after 1-2 random actions.
  int random_walk = 2;        ///< After random_walk_steps random actions from the start.
  int random_walk_steps = 8;
  int random_free = 2;        ///< Uniform free poses, any yaw, horizon 0/30/60.
};

/// Extra views for the stop controller's fit only (stage 4), off by default. The planner
/// walks mostly where the target is out of sight, so the controller must see many more
/// of the false detections there than the detector's own views hold (docs/detector.md).
struct ControllerViewConfig {
  int random_walk = 0;             ///< Walks from the start, 1..random_walk_max_steps random actions.
  int random_walk_max_steps = 30;
  int random_free = 0;             ///< Uniform free poses, as ViewConfig::random_free.
  /// A planner's searches of the train samples: an episode log (aos_eval --split train
  /// --episodes; docs/formats.md). Each episode's actions are replayed from its sample's
  /// start (the simulator is deterministic) and `rollout_views` of its steps, evenly
  /// spread with the last (the stop) included, become views. Empty: none. A relative path
  /// is read from the config file's folder.
  std::filesystem::path rollouts;
  int rollout_views = 8;
  std::string rollouts_hash;  ///< FNV-1a 64 of the log's bytes (set on loading; in canonical()).
  bool any() const { return random_walk > 0 || random_free > 0 || !rollouts.empty(); }
};

struct LabelConfig {
  double min_purity = 0.7;    ///< Share of a proposal's pixels on its dominant instance...
  double min_coverage = 0.6;  ///< ...and share of that instance's visible pixels it holds:
                              ///< both met -> the instance's class; purity met but coverage
  double ignore_coverage = 0.3;  ///< in [ignore_coverage, min_coverage) -> left out.
  int negatives_per_view = 8;    ///< "other" proposals kept per view (seeded choice).
  /// Hard negatives, off at 0: after a first classifier fit, the `hard_negatives_per_view`
  /// "other" proposals of each view that it takes most for a target class (of a seeded
  /// pool of `hard_negative_pool` beyond the random ones) are added and the classifier is
  /// fitted again. The box heads do not use negatives; the controller sees the new one's
  /// detections.
  int hard_negatives_per_view = 0;
  int hard_negative_pool = 48;
};

struct DetectorFitConfig {
  int format_version = 1;
  std::uint64_t seed = 20211020;
  ViewConfig views;
  ControllerViewConfig controller_views;
  LabelConfig labels;
  detect::ProposalOptions proposals;
  solvers::SoftmaxFitOptions classifier = {64, 1e-4, 300, 1};
  solvers::HuberLinearFitOptions box_head = {1.0, 1e-3, 50};
  solvers::HuberMlpFitOptions controller = {32, 1e-4, 1.0, 300, 2};
  float presence_threshold = 0.05f;
  /// DetectorModel::selection_within: 0 = the most likely proposal (the models before).
  float selection_within = 0.0f;
  /// DetectorModel::frame_base_trim: 0 = the footprint of every point (the models before).
  float frame_base_trim = 0.0f;
  /// DetectorModel::box_input_version: 2 adds the logs of the visible extents.
  int box_input_version = 1;

  /// One line per field, for the config hash.
  std::string canonical() const;
};

/// @throws InputError "PATH: key 'a.b': problem".
DetectorFitConfig load_detector_fit_config(const std::filesystem::path& path);
/// `base_dir`: where a relative controller_views.rollouts is read from (load_...: the
/// config file's folder).
DetectorFitConfig parse_detector_fit_config(const std::string& text, const std::string& source,
                                            const std::filesystem::path& base_dir = ".");

}  // namespace aos::train
