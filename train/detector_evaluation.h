#pragma once
// Single-view evaluation of a detector model (aos_fit_detector --evaluate; docs/detector.md,
// "Evaluation"): at each sample's oracle final pose, recall@0.25 and mean IoU per category,
// distance and visible-fraction bin, the classifier's proposal confusion matrix, AP@0.25
// (detections ranked by the controller's predicted IoU) and the controller's calibration.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "train/detector_training.h"

namespace aos::train {

struct DetectorEvaluation {
  std::vector<ViewResult> views;
};

DetectorEvaluation evaluate_detector(const detect::DetectorModel& model, const std::vector<benchmark::Sample>& samples,
                                     int threads, const std::function<void(int, int)>& progress = {});

/// Summary figures of an evaluation.
struct EvaluationSummary {
  int views = 0;
  double recall = 0.0;          ///< % of views with a detection of IoU > 0.25.
  double mean_iou = 0.0;        ///< Over all views (0 without a detection).
  double ap = 0.0;              ///< AP@0.25, %.
  double stop_agreement = 0.0;  ///< % of views where (confidence > 0.25) == (IoU > 0.25).
  double confidence_mae = 0.0;  ///< Mean |confidence - IoU| over detections.
};
EvaluationSummary summarise(const std::vector<ViewResult>& views);

/// Markdown tables: overall, per category, per distance and visible-fraction bin, confusion.
std::string evaluation_table(const DetectorEvaluation& e);
/// The JSON report (docs/formats.md, "Detector evaluation report").
std::string evaluation_json(const DetectorEvaluation& e, const std::string& split, const std::string& model_path);
/// The model's metadata with the val figures added. No wall time: a model file is the same
/// bytes for the same config and benchmark, and the planners record its file hash.
std::string with_val_metrics(const std::string& metadata_json, const DetectorEvaluation& e);
/// Predicted against true IoU: a scatter of detections, binned means and the diagonal
/// (PNG, written atomically). @throws InputError if the file cannot be written.
void write_calibration_plot(const DetectorEvaluation& e, const std::filesystem::path& path);

}  // namespace aos::train
