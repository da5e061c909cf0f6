#pragma once
// Pieces the detector's and the track's fits share (docs/detector.md, "Fitting"): logged
// searches read back as actions per train sample, the columns' standardisation and the
// fits' one-line summaries.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "solvers/detector_fits.h"
#include "src/benchmark/sample.h"
#include "src/sim/agent.h"

namespace aos::train {

/// The actions of an episode log's searches (the text `bytes` of `source`), by index of
/// `samples` (nullopt: not searched). Every episode must be of a sample of `split`, of one
/// of `samples` (others are skipped), with its target, once, with known action names;
/// `key` names the config key in errors. @throws InputError "SOURCE: ...", also when no
/// episode is of `samples`.
std::vector<std::optional<std::vector<sim::Action>>> read_logged_searches(const std::string& bytes,
                                                                          const std::string& source,
                                                                          const std::vector<benchmark::Sample>& samples,
                                                                          const std::string& key, int* episodes_used,
                                                                          const std::string& split = "train");

/// "WHAT: N iterations, cost A -> B, TERMINATION".
std::string summary_line(const std::string& what, const solvers::FitSummary& s);
nlohmann::ordered_json summary_json(const solvers::FitSummary& s);
/// Mean and standard deviation of each column of X (scale 1 for a constant column).
void standardisation(const Eigen::MatrixXd& X, Eigen::VectorXf& mean, Eigen::VectorXf& scale);

}  // namespace aos::train
