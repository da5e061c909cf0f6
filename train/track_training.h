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
#include <memory>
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
  /// The same planner's searches of the val split (optional): replayed with the fitted
  /// controller, they choose the stop threshold, the one of `thresholds` with the largest
  /// R@30 (the smallest on ties). Without them the threshold is 0.25.
  std::filesystem::path val_searches;
  std::string val_searches_hash;
  std::vector<double> thresholds = {0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8};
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

/// Fits the track model's controller on `train`'s searches, then (with val_searches)
/// chooses its stop threshold on `val`'s. `detector_hash` is the file hash of the detector
/// model (recorded in the result).
/// @throws InputError if a sample is not of its split or a log holds none of them.
detect::TrackModel fit_track_model(const detect::DetectorModel& detector, const std::string& detector_hash,
                                   const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                                   const TrackFitConfig& config, const TrackFitOptions& options);

/// One threshold's outcome on replayed searches: the stop at the first step whose best
/// track's predicted IoU exceeds it, else judged at step 30 (as aos_eval judges).
struct ThresholdOutcome {
  double threshold = 0.0;
  double r30 = 0.0, r10 = 0.0;     ///< %.
  double miou30 = 0.0;             ///< %.
  double mel30 = 0.0;              ///< Mean episode length at T = 30.
  int wrong_object_stops = 0;      ///< Stops on a box of IoU 0.
};

/// A replayed search's best track per step: the predicted IoU and the box's exact IoU with
/// the truth (what the fit's threshold sweep reads).
struct ReplayedSearch {
  std::vector<float> confidence;
  std::vector<double> iou;
  std::vector<char> has_box;
};
std::vector<ThresholdOutcome> sweep_thresholds(const std::vector<ReplayedSearch>& searches,
                                               const std::vector<double>& thresholds);

}  // namespace aos::train
