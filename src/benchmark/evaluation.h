#pragma once
// Running a split of the benchmark through Algorithm 1 and reporting the paper's metrics
// (docs/benchmark.md, "Evaluation").

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/episode.h"
#include "src/benchmark/runner.h"
#include "src/benchmark/sample.h"

namespace aos::benchmark {

/// A detector and the stop controller that scores its detections, made per worker.
struct AgentParts {
  std::unique_ptr<Detector> detector;
  std::unique_ptr<StopController> stop;
  /// Optional: the learned planner built with them (sharing their frame analysis), used
  /// for policy "learned" instead of make_policy.
  std::unique_ptr<Policy> policy;
};

/// A model file an evaluation read, recorded in its report.
struct ModelFileRecord {
  std::string role;  ///< "detector" or "planner".
  std::string path;
  std::string hash;  ///< FNV-1a 64 of the file's bytes, 16 hex digits.
};

struct EvaluationOptions {
  std::string method;              ///< The method name the run was set up from (empty: set by hand).
  std::string policy = "random";   ///< none (ND: the start view only) | random | oracle | learned
  std::string detector = "gt";     ///< gt (oracle diagnostic) | learned
  std::string stop = "gt";         ///< gt (oracle diagnostic) | learned (needs detector learned) |
                                   ///< tracked (the target track's stop; detector learned) |
                                   ///< policy (the learned policy's stop action, NC-CSASR)
  /// runner.stop_threshold was given (aos_eval --stop-threshold); otherwise the tracked
  /// stop takes its track model's threshold (chosen on val).
  bool stop_threshold_set = false;
  RunnerOptions runner;            ///< T_max = 30.
  /// Policy "learned": how the planner picks its actions (recorded in the report; the
  /// tool builds the planner with them).
  std::string planner_actions = "sample";  ///< sample (a ~ pi) | greedy
  double planner_temperature = 1.0;        ///< sample: softmax(logits / temperature)
  /// Policies dqn and dnn-rl: the loop breaker's probability of a random action (< 0: the
  /// model's own, its training config's).
  double test_epsilon = -1.0;
  int threads = 2;
  std::vector<ModelFileRecord> model_files;  ///< Recorded in the report ("models").
  /// Non-empty: why this run is a diagnostic and not a result (a planner evaluated on a
  /// detector it was not trained with). Recorded in the report as "diagnostic".
  std::string diagnostic;
  /// Non-empty: the world-2 options this run changed from the benchmark's (aos_eval
  /// --noise-multiplier, --actuation-noise: a robustness run), recorded as "world_overrides".
  std::string world_overrides;
  /// Makes the learned detector and controller (set by the tool for "learned": this
  /// library does not know how they are built). Called once per worker thread.
  std::function<AgentParts()> make_learned;
  /// Makes the learned planner (for policy "learned"), once per worker thread.
  std::function<std::unique_ptr<Policy>()> make_policy;
};

/// True when the named component reads ground truth (labelled in every report).
bool is_oracle_diagnostic(const std::string& component);

/// The episode spec of a sample (start pose, labels, per-sample policy seed).
EpisodeSpec episode_spec(const Sample& sample);

/// @throws InputError for an unknown policy, detector or stop name, or a learned stop with
/// the gt detector.
void check_evaluation_options(const EvaluationOptions& options);

/// Runs every sample; records in sample order whatever the thread count. With policy
/// "none" each episode is the start view alone (one step), as the paper's ND baseline.
/// @throws InputError for an unknown policy, detector or stop name, a learned stop with
/// the gt detector, or "learned" without make_learned.
std::vector<EpisodeRecord> run_samples(const std::vector<Sample>& samples, const EvaluationOptions& options);

/// One worker of run_samples: its simulator, detector, stop controller and policy.
struct EvaluationWorker {
  sim::Env env;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<StopController> stop;
  std::unique_ptr<Policy> policy;
};
/// Workers kept between calls by a caller that evaluates the same way again and again
/// (A2C's validation at each curve point): they are made at the first call, so that their
/// buffers (the frame analysis alone is several MB) are allocated once, not at every call
/// (docs/reliability.md, "Soak"). Each call must have the same options; what the parts read
/// that changes (a planner's weights) the caller updates in place. Not for the oracle
/// policy, which holds the samples.
using EvaluationWorkers = std::vector<std::unique_ptr<EvaluationWorker>>;
std::vector<EpisodeRecord> run_samples(const std::vector<Sample>& samples, const EvaluationOptions& options,
                                       EvaluationWorkers* keep);

/// The JSON report (docs/formats.md, "Evaluation report"): {["method"], "split", "policy",
/// "detector", "stop", "stop_threshold", ["planner_actions", "planner_temperature"], ["test_epsilon"],
/// "oracle_diagnostic", ["diagnostic"], "episodes", "metrics": {"<T>": {"all"|"easy"|"moderate"|"hard"|
/// <category>: {"R", "MIoU", "MEL", "SPL", "stop_error_rate", "R_ci", "MIoU_ci", "MEL_ci",
/// "SPL_ci", "stop_error_rate_ci", "episodes"}}}, ["models": {role: {"path", "hash"}}]}; R,
/// MIoU, SPL and the stop error rate in percent; a category ("Box", ...) only when it has
/// episodes; the bracketed keys only when set.
std::string report_json(const std::string& split, const EvaluationOptions& options,
                        const std::vector<EpisodeRecord>& records, const std::vector<int>& budgets);

}  // namespace aos::benchmark
