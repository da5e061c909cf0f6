#pragma once
// The learned detector and stop controller's parameters, and their model file
// (docs/formats.md, "Detector model"). Fitted by aos_fit_detector; read by every tool that
// runs the learned detector.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "src/common/mlp.h"
#include "src/detect/box_head.h"
#include "src/detect/proposals.h"
#include "src/detect/region_features.h"

namespace aos::detect {

inline constexpr int kModelFormatVersion = 1;
/// The six targets in the paper's order, then "other".
inline constexpr int kClassCount = 7;
inline constexpr int kOtherClass = 6;
/// Standardised region features, box inputs (without the constant), class scores,
/// log p(target), log(predicted / visible) extents, target one-hot.
inline constexpr int kControllerInputCount = kRegionFeatureCount + (kBoxInputCount - 1) + kClassCount + 1 + 3 + 6;

struct BoxHead {
  Eigen::Matrix<float, kBoxOutputCount, kBoxInputCount> weights =
      Eigen::Matrix<float, kBoxOutputCount, kBoxInputCount>::Zero();
  Eigen::Vector3f mean_log_size = Eigen::Vector3f::Zero();  ///< footprint, footprint, height
  /// The weights of box_log_inputs (box input version 2); zero in version 1.
  Eigen::Matrix<float, kBoxOutputCount, kBoxLogInputCount> log_weights =
      Eigen::Matrix<float, kBoxOutputCount, kBoxLogInputCount>::Zero();
};

struct DetectorModel;
/// @throws InputError "MODEL: field 'world': fitted on world A, but BENCHMARK is world B ..."
void check_model_world(const DetectorModel& model, const std::string& model_path, int benchmark_world,
                       const std::string& benchmark);

struct DetectorModel {
  int format_version = kModelFormatVersion;
  int feature_version = kFeatureVersion;
  std::string config_hash;       ///< Of the fitting config (hex FNV-1a).
  /// The world of the benchmark it was fitted on ("world" in the file, absent for world 1):
  /// the tools refuse it on another world's benchmark (check_model_world).
  int world = 1;
  ProposalOptions proposals;     ///< As used when fitting.
  Eigen::VectorXf feature_mean, feature_scale;  ///< Standardisation of region features.
  Mlp classifier;                               ///< kRegionFeatureCount -> kClassCount logits.
  std::array<BoxHead, 6> box_heads;             ///< One per target category.
  /// 1: the heads read box_inputs; 2: box_inputs and box_log_inputs (box_head.h).
  int box_input_version = 1;
  Eigen::VectorXf controller_mean, controller_scale;
  Mlp controller;                               ///< kControllerInputCount -> predicted IoU.
  float presence_threshold = 0.05f;  ///< Smallest p(target) reported as a detection.
  /// Which proposal is the target's detection (docs/detector.md, "Selection"). 0: the one
  /// with the largest p(target) (the models before the option). In (0, 1]: of the proposals
  /// with p(target) >= this times the largest, the one the controller predicts the
  /// highest IoU for.
  float selection_within = 0.0f;
  /// The box frame's footprint leaves out the points this share of a region's height above
  /// its lowest one (region_frame); 0: every point (the models before the option).
  float frame_base_trim = 0.0f;
  std::string metadata_json = "{}";  ///< Training set sizes, fit summaries, val metrics.
};

/// The model as the JSON text of its file (floats with 9 significant digits: exact).
std::string detector_model_json(const DetectorModel& model);
/// Parses and checks a model file's text. @throws InputError "SOURCE: problem" for bad
/// JSON, a wrong format or feature version, a missing field or a wrong shape.
DetectorModel parse_detector_model(const std::string& text, const std::string& source);
/// @throws InputError as parse_detector_model, or "PATH: cannot open for reading".
DetectorModel read_detector_model(const std::filesystem::path& path);

}  // namespace aos::detect
