#pragma once
// Running a split of the benchmark through Algorithm 1 and reporting the paper's metrics
// (docs/benchmark.md, "Evaluation").

#include <string>
#include <vector>

#include "src/benchmark/episode.h"
#include "src/benchmark/runner.h"
#include "src/benchmark/sample.h"

namespace aos::benchmark {

struct EvaluationOptions {
  std::string policy = "random";   ///< random | oracle
  std::string detector = "gt";     ///< gt (oracle diagnostic)
  std::string stop = "gt";         ///< gt (oracle diagnostic)
  RunnerOptions runner;            ///< T_max = 30.
  int threads = 2;
};

/// True when the named component reads ground truth (labelled in every report).
bool is_oracle_diagnostic(const std::string& component);

/// The episode spec of a sample (start pose, labels, per-sample policy seed).
EpisodeSpec episode_spec(const Sample& sample);

/// Runs every sample; records in sample order whatever the thread count.
/// @throws InputError for an unknown policy, detector or stop name.
std::vector<EpisodeRecord> run_samples(const std::vector<Sample>& samples, const EvaluationOptions& options);

/// The JSON report: {"split", "policy", "detector", "stop", "oracle_diagnostic", "episodes",
/// "metrics": {"<T>": {"all"|"easy"|"moderate"|"hard": {"R", "MIoU", "MEL", "SPL", "R_ci",
/// "MIoU_ci", "MEL_ci", "SPL_ci", "episodes"}}}}, R, MIoU and SPL in percent.
std::string report_json(const std::string& split, const EvaluationOptions& options,
                        const std::vector<EpisodeRecord>& records, const std::vector<int>& budgets);

}  // namespace aos::benchmark
