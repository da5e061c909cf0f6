#pragma once
// The tracked stop's model (docs/formats.md, "Track model"): the target track's options
// and the controller that predicts the IoU of a track's fused box with the truth from the
// track's features (target_track.h). Fitted by `aos_fit_detector --track` on a detector;
// it names that detector by its file's hash, and the tools refuse it beside another.

#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "src/common/mlp.h"
#include "src/detect/target_track.h"

namespace aos::detect {

inline constexpr int kTrackModelFormatVersion = 1;

struct TrackModel {
  int format_version = kTrackModelFormatVersion;
  std::string config_hash;    ///< Of the fitting config (hex FNV-1a).
  std::string detector_hash;  ///< FNV-1a 64 of the detector model file it was fitted with.
  int world = 1;
  TrackOptions options;
  /// The stop: when the best track's predicted IoU exceeds this. Chosen on val by the fit
  /// (the largest R@30 over a grid, on the val searches replayed), 0.25 without val searches.
  double stop_threshold = 0.25;
  Eigen::VectorXf controller_mean, controller_scale;  ///< Standardisation of the features.
  Mlp controller;                                     ///< kTrackFeatureCount -> predicted IoU.
  std::string metadata_json = "{}";
};

/// Every option of TrackOptions by its key, for the model file and the fit config alike:
/// f(key, field) with field a double&, float& int& or bool&.
template <typename Options, typename F>
void visit_track_options(Options& o, F&& f) {
  f("max_tracks", o.max_tracks);
  f("max_views", o.max_views);
  f("max_candidates", o.max_candidates);
  f("gate_iou", o.gate_iou);
  f("gate_center_m", o.gate_center_m);
  f("gate_radius_share", o.gate_radius_share);
  f("view_weight_power", o.view_weight_power);
  f("union_refit", o.union_refit);
  f("union_quantile", o.union_quantile);
  f("voxel_m", o.voxel_m);
  f("voxel_capacity", o.voxel_capacity);
  f("miss_penalty", o.miss_penalty);
  f("miss_max_range_m", o.miss_max_range_m);
  f("view_log_odds_max", o.view_log_odds_max);
}

/// The predicted IoU of a track's box (the controller on standardised features).
float track_controller_output(const TrackModel& model, const TrackFeatures& features, Eigen::VectorXf& x_scratch,
                              Eigen::VectorXf& hidden_scratch);

std::string track_model_json(const TrackModel& model);
/// @throws InputError "SOURCE: field 'F': problem".
TrackModel parse_track_model(const std::string& text, const std::string& source);
TrackModel read_track_model(const std::filesystem::path& path);
/// @throws InputError "TRACK: field 'detector_hash': fitted with detector H1, but DETECTOR
/// is H2 ..." when the track model was fitted beside another detector file.
void check_track_detector(const TrackModel& model, const std::string& track_path, const std::string& detector_hash,
                          const std::string& detector_path);

}  // namespace aos::detect
