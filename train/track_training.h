#pragma once
// Fitting the tracked stop's controller (docs/detector.md, "The target track"): a
// planner's logged searches of the train split are replayed step by step with the
// detector and the target tracker, and every live track at every step becomes a row: its
// features (target_track.h) and the exact IoU of its fused box with the truth. Two fully
// connected layers, smooth-L1 on the IoU, positives (IoU > 0.25) and negatives weighted to
// equal totals, Ceres L-BFGS: the frame controller's fit on the track's rows.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "solvers/detector_fits.h"
#include "src/benchmark/sample.h"
#include "src/detect/detector_model.h"
#include "src/detect/track_model.h"

namespace aos::train {

struct TrackFitConfig {
  int format_version = 1;
  detect::TrackOptions track;
  solvers::HuberMlpFitOptions controller = {32, 1e-4, 1.0, 300, 3};
  /// The searches (an episode log of train samples, aos_eval --split train --episodes);
  /// relative paths are read from the config file's folder. Required.
  std::filesystem::path searches;
  std::string searches_hash;  ///< FNV-1a 64 of the log's bytes (in canonical(), not the path).
  /// One line per field, for the config hash.
  std::string canonical() const;
};

/// @throws InputError "PATH: key 'a.b': problem".
TrackFitConfig load_track_fit_config(const std::filesystem::path& path);
TrackFitConfig parse_track_fit_config(const std::string& text, const std::string& source,
                                      const std::filesystem::path& base_dir = ".");

struct TrackFitOptions {
  int threads = 2;
  std::function<void(const std::string&, int, int)> progress;
  std::function<void(const std::string&)> log;
};

/// One row of the fit: a live track at one step of a replayed search.
struct TrackRow {
  detect::TrackFeatures features;
  double iou = 0.0;          ///< Exact IoU of the track's fused box with the truth.
  double frame_iou = 0.0;    ///< IoU of that frame's single-frame box of the track (0 when not seen).
  int step = 0;
};

/// The rows of one search: the sample's start, then its logged actions replayed (the
/// simulator is deterministic), the detector and a tracker run on every frame.
std::vector<TrackRow> replay_search_rows(const detect::DetectorModel& detector, const detect::TrackOptions& options,
                                         const benchmark::Sample& sample, const std::vector<sim::Action>& actions);

/// Fits the track model's controller on `train`'s searches. `detector_hash` is the file
/// hash of the detector model (recorded in the result).
/// @throws InputError if a sample is not of the train split or the log holds none of them.
detect::TrackModel fit_track_model(const detect::DetectorModel& detector, const std::string& detector_hash,
                                   const std::vector<benchmark::Sample>& train, const TrackFitConfig& config,
                                   const TrackFitOptions& options);

}  // namespace aos::train
