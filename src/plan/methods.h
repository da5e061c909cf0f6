#pragma once
// The named methods of the paper's tables (docs/benchmark.md, "Methods by name"): one name
// sets the policy, the detector, the stop rule and the model files of a row, for `aos_eval --method`,
// the Python module (`aos.methods()`, `aos.Planner.from_method`) and scripts/reproduce.
// A new method is one entry in methods.cpp.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "src/benchmark/evaluation.h"

namespace aos::plan {

struct Method {
  std::string name;         ///< The flag's value: "csasr".
  std::string row;          ///< The paper's name for the row: "CSASR".
  std::string description;  ///< One line: what it is.
  std::string policy;       ///< benchmark::EvaluationOptions::policy.
  std::string detector = "learned";
  std::string stop = "learned";
  /// The planner model, relative to the models folder; empty when the policy has none.
  std::string planner_model;
  /// The training config that made planner_model, relative to the source tree.
  std::string config;
  /// Another name of the same row ("lambda-1e-3" is "csasr"); empty for a method of its own.
  std::string same_as;
};

/// Every method in listing order.
const std::vector<Method>& methods();

/// @throws InputError "unknown method 'x' (known: nd, ra, ...)".
const Method& find_method(std::string_view name);

/// The text of `aos_eval --list-methods`: per method its name, its paper row, the model
/// file under `models_dir` (marked "missing" when absent) and what it is.
std::string method_listing(const std::filesystem::path& models_dir);

/// The same as JSON, for scripts: [{"name", "row", "description", "policy", "detector",
/// "stop", "planner_model" (the path under models_dir, or null), "model_present", "config",
/// "same_as" (or null)}].
std::string method_listing_json(const std::filesystem::path& models_dir);

/// The model files an evaluation reads.
struct AgentFiles {
  std::filesystem::path detector_model = "models/detector.json";
  std::filesystem::path planner_model = "models/planner.bin";
  /// The tracked stop's model, read with stop "tracked" only.
  std::filesystem::path track_model = "models/track.json";
  /// A planner whose recorded detector hash differs from the detector file's is an error,
  /// unless this is set (aos_eval --allow-detector-mismatch): then the run goes on and its
  /// report is marked a diagnostic ("diagnostic" names both hashes). For measuring a
  /// refitted detector or controller under an existing planner before retraining it.
  bool allow_detector_mismatch = false;
  /// The benchmark's world and folder: a detector fitted on another world is refused.
  int world = 1;
  std::string benchmark = "the benchmark";
};

/// Where the shipped models of world `world` live: models/ for world 1, models/worldN/.
std::filesystem::path world_models_dir(int world);

/// Refuses a method whose model files are missing for the benchmark's world, naming the
/// command that makes them. @throws InputError.
void check_method_files(const Method& method, const AgentFiles& files, int world, const std::string& benchmark);

/// The files of `method` under `models_dir` (detector.json and the method's planner).
AgentFiles method_files(const Method& method, const std::filesystem::path& models_dir);

/// Sets options' method, policy, detector and stop names from `method`.
void apply_method(const Method& method, benchmark::EvaluationOptions* options);

/// Loads the models that options' policy, detector and stop names need and sets
/// make_learned (and the learned planner, sharing the detector's frame analysis) and the
/// options' model records. Nothing is loaded for a run without learned parts.
/// @throws InputError "PATH: problem" for a missing or bad model, a planner trained with
/// another detector file (unless files.allow_detector_mismatch), or `--stop policy` with a planner that has no stop action.
void attach_learned_agent(const AgentFiles& files, benchmark::EvaluationOptions* options);

}  // namespace aos::plan
