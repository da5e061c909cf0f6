#include "train/fit_common.h"

#include <cstdio>
#include <map>

#include "src/benchmark/episode_log.h"
#include "src/common/error.h"

namespace aos::train {

std::vector<std::optional<std::vector<sim::Action>>> read_logged_searches(const std::string& bytes,
                                                                          const std::string& source,
                                                                          const std::vector<benchmark::Sample>& train,
                                                                          const std::string& key, int* episodes_used,
                                                                          const std::string& split) {
  std::vector<std::optional<std::vector<sim::Action>>> out(train.size());
  *episodes_used = 0;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < train.size(); ++i) index[train[i].id] = i;
  // A full episode log is checked whole; a searches file (docs/formats.md) holds only each
  // search's sample, target and actions, as their first line says.
  const bool slim = bytes.find("\"steps\"") == std::string::npos && !bytes.empty();
  std::vector<benchmark::EpisodeRecord> records;
  if (slim) {
    size_t line_start = 0;
    for (int line = 1; line_start < bytes.size(); ++line) {
      size_t end = bytes.find('\n', line_start);
      if (end == std::string::npos) end = bytes.size();
      const std::string text = bytes.substr(line_start, end - line_start);
      line_start = end + 1;
      if (text.empty()) continue;
      const std::string where = source + ":" + std::to_string(line);
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(text);
      } catch (const nlohmann::json::parse_error& e) {
        throw InputError(where + ": not JSON: " + e.what());
      }
      if (!j.is_object() || !j.contains("sample_id") || !j["sample_id"].is_string() || !j.contains("actions") ||
          !j["actions"].is_array()) {
        throw InputError(where + ": expected {\"sample_id\": ..., \"target\": ..., \"actions\": [...]}");
      }
      benchmark::EpisodeRecord r;
      r.sample_id = j["sample_id"].get<std::string>();
      if (j.contains("target") && j["target"].is_string()) r.target = j["target"].get<std::string>();
      int t = 0;
      for (const auto& a : j["actions"]) {
        if (!a.is_string()) throw InputError(where + ": field 'actions': expected action names");
        benchmark::StepRecord step;
        step.t = ++t;
        step.action = a.get<std::string>();
        r.steps.push_back(step);
      }
      benchmark::StepRecord last;  // the last frame: no action
      last.t = ++t;
      r.steps.push_back(last);
      records.push_back(std::move(r));
    }
  } else {
    records = benchmark::parse_episode_log(bytes, source);
  }
  for (const benchmark::EpisodeRecord& r : records) {
    if (r.sample_id.rfind(split + "-", 0) != 0) {
      throw InputError(source + ": episode of sample '" + r.sample_id + "': not a " + split + " sample (" + key +
                       " replays searches of " + split + " rooms only)");
    }
    const auto it = index.find(r.sample_id);
    if (it == index.end()) continue;  // a sample this fit does not use (--samples)
    const benchmark::Sample& s = train[it->second];
    if (!r.target.empty() && r.target != sim::category_name(s.target)) {
      throw InputError(source + ": episode of sample '" + r.sample_id + "': target " + r.target + ", but the sample's is " +
                       std::string(sim::category_name(s.target)) + " (a log of another benchmark?)");
    }
    if (out[it->second]) throw InputError(source + ": sample '" + r.sample_id + "' has two episodes");
    std::vector<sim::Action> actions;
    for (const benchmark::StepRecord& step : r.steps) {
      if (step.action.empty()) break;  // the last step (stop or budget)
      const auto a = sim::action_from_name(step.action);
      if (!a) throw InputError(source + ": sample '" + r.sample_id + "', step " + std::to_string(step.t) +
                               ": unknown action '" + step.action + "'");
      actions.push_back(*a);
    }
    out[it->second] = std::move(actions);
    ++*episodes_used;
  }
  if (*episodes_used == 0) throw InputError(source + ": no episode of the fit's " + split + " samples (" + key + ")");
  return out;
}

std::string summary_line(const std::string& what, const solvers::FitSummary& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %d iterations, cost %.6g -> %.6g, %s", what.c_str(), s.iterations, s.initial_cost,
                s.final_cost, s.termination.c_str());
  return buf;
}

nlohmann::ordered_json summary_json(const solvers::FitSummary& s) {
  nlohmann::ordered_json j;
  j["iterations"] = s.iterations;
  j["initial_cost"] = s.initial_cost;
  j["final_cost"] = s.final_cost;
  j["termination"] = s.termination;
  return j;
}

// Mean and standard deviation of each column (scale 1 for constant columns).
void standardisation(const Eigen::MatrixXd& X, Eigen::VectorXf& mean, Eigen::VectorXf& scale) {
  const Eigen::VectorXd m = X.colwise().mean().transpose();
  Eigen::VectorXd sd = ((X.rowwise() - m.transpose()).array().square().colwise().mean()).sqrt().transpose();
  for (Eigen::Index i = 0; i < sd.size(); ++i) sd(i) = sd(i) > 1e-6 ? sd(i) : 1.0;
  mean = m.cast<float>();
  scale = sd.cast<float>();
}


}  // namespace aos::train
