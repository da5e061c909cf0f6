#include "src/benchmark/evaluation.h"

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "src/benchmark/episode_log.h"
#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::benchmark {

namespace {

// Replays the sample's oracle actions, then turns on the spot.
class OraclePolicy final : public Policy {
 public:
  explicit OraclePolicy(const std::vector<Sample>& samples) {
    for (const Sample& s : samples) actions_[s.id] = s.oracle_actions;
  }
  std::string name() const override { return "oracle"; }
  void begin_episode(const std::string& id, std::uint64_t) override {
    current_ = &actions_.at(id);
    next_ = 0;
  }
  sim::Action act(const sim::Observation&, sim::Category, int) override {
    if (next_ < current_->size()) return (*current_)[next_++];
    return sim::Action::kRotateLeft;
  }

 private:
  std::map<std::string, std::vector<sim::Action>> actions_;
  const std::vector<sim::Action>* current_ = nullptr;
  size_t next_ = 0;
};

}  // namespace

bool is_oracle_diagnostic(const std::string& component) { return component == "gt" || component == "oracle"; }

EpisodeSpec episode_spec(const Sample& s) {
  EpisodeSpec spec;
  spec.id = s.id;
  spec.scene = s.scene_spec();
  spec.start = s.start;
  spec.difficulty = s.difficulty;
  spec.oracle_length = s.oracle_length;
  spec.policy_seed = mix_seed(s.seed, 0xE7A1);
  return spec;
}

void check_evaluation_options(const EvaluationOptions& options) {
  if (options.policy != "random" && options.policy != "oracle" && options.policy != "none" &&
      options.policy != "learned" && options.policy != "frontier" && options.policy != "dnn-rl" &&
      options.policy != "dqn" && options.policy != "cmp") {
    throw InputError("--policy: unknown policy '" + options.policy +
                     "' (none, random, oracle, learned, frontier, dnn-rl, dqn, cmp)");
  }
  if ((options.policy == "frontier" || options.policy == "dnn-rl" || options.policy == "dqn" ||
       options.policy == "cmp") &&
      options.detector != "learned") {
    throw InputError("--policy " + options.policy + " needs --detector learned: it acts on what the learned detector reports");
  }
  if (options.detector != "gt" && options.detector != "learned") {
    throw InputError("--detector: unknown detector '" + options.detector + "' (gt, learned)");
  }
  if (options.stop != "gt" && options.stop != "learned" && options.stop != "tracked" && options.stop != "policy") {
    throw InputError("--stop: unknown stop controller '" + options.stop + "' (gt, learned, tracked, policy)");
  }
  if (options.stop == "policy" && options.policy != "learned") {
    throw InputError("--stop policy needs --policy learned with a stop action (NC-CSASR)");
  }
  const double threshold = options.runner.stop_threshold;
  if (!(threshold > 0.0 && threshold < 1.0)) {
    throw InputError("--stop-threshold: must be in (0, 1), got " + std::to_string(threshold));
  }
  if (threshold != kSuccessIou && options.stop != "learned" && options.stop != "tracked") {
    throw InputError("--stop-threshold: applies to --stop learned or tracked only (the gt stop is IoU > 0.25 by definition)");
  }
  if ((options.stop == "learned" || options.stop == "tracked") && options.detector != "learned") {
    throw InputError("--stop " + options.stop +
                     " needs --detector learned: the controller scores the learned detector's own detections");
  }
  if (options.planner_actions != "sample" && options.planner_actions != "greedy") {
    throw InputError("--planner-actions: unknown mode '" + options.planner_actions + "' (sample, greedy)");
  }
  const double temperature = options.planner_temperature;
  if (!(temperature > 0.0 && temperature <= 100.0)) {
    throw InputError("--planner-temperature: must be in (0, 100], got " + std::to_string(temperature));
  }
  if (temperature != 1.0 && (options.policy != "learned" || options.planner_actions != "sample")) {
    throw InputError("--planner-temperature: applies to --policy learned with --planner-actions sample only");
  }
  if (options.planner_actions != "sample" && options.policy != "learned" && options.policy != "cmp") {
    throw InputError("--planner-actions: applies to --policy learned and cmp only");
  }
  if (options.test_epsilon >= 0.0 && options.policy != "dqn" && options.policy != "dnn-rl") {
    throw InputError("--test-epsilon: applies to --policy dqn and dnn-rl only");
  }
  if (options.test_epsilon > 1.0) {
    throw InputError("--test-epsilon: must be in [0, 1], got " + std::to_string(options.test_epsilon));
  }
}

std::vector<EpisodeRecord> run_samples(const std::vector<Sample>& samples, const EvaluationOptions& options) {
  return run_samples(samples, options, nullptr);
}

std::vector<EpisodeRecord> run_samples(const std::vector<Sample>& samples, const EvaluationOptions& options,
                                       EvaluationWorkers* keep) {
  check_evaluation_options(options);
  const bool learned = options.detector == "learned" || options.stop == "learned" || options.stop == "tracked";
  if (learned && !options.make_learned) throw InputError("the learned detector is not available in this tool");
  const bool made_policy = options.policy == "learned" || options.policy == "frontier" || options.policy == "dnn-rl" ||
                           options.policy == "dqn" || options.policy == "cmp";
  if (made_policy && !options.make_policy) throw InputError("the " + options.policy + " policy is not available in this tool");
  AOS_DEMAND(keep == nullptr || options.policy != "oracle");
  RunnerOptions runner = options.runner;
  if (options.policy == "none") runner.max_steps = 1;
  std::vector<EpisodeRecord> records(samples.size());
  std::atomic<size_t> next{0};
  std::string error;
  std::mutex error_mutex;
  const int thread_count = std::max(1, options.threads);
  if (keep != nullptr && static_cast<int>(keep->size()) < thread_count) keep->resize(static_cast<size_t>(thread_count));
  auto make_worker = [&] {
    auto w = std::make_unique<EvaluationWorker>();
    AgentParts parts;
    if (learned) parts = options.make_learned();
    w->detector = options.detector == "learned" ? std::move(parts.detector) : make_gt_detector(w->env);
    w->stop = options.stop == "learned" || options.stop == "tracked" ? std::move(parts.stop)
              : options.stop == "policy"                            ? make_never_stop()
                                                                    : make_gt_stop(w->env);
    w->policy = options.policy == "oracle" ? std::unique_ptr<Policy>(new OraclePolicy(samples))
                : made_policy              ? (parts.policy ? std::move(parts.policy) : options.make_policy())
                                           : make_random_policy();
    return w;
  };
  auto worker = [&](int t) {
    std::unique_ptr<EvaluationWorker> own;
    EvaluationWorker* w = nullptr;
    if (keep != nullptr) {
      std::unique_ptr<EvaluationWorker>& kept = (*keep)[static_cast<size_t>(t)];
      if (kept == nullptr) kept = make_worker();
      w = kept.get();
    } else {
      own = make_worker();
      w = own.get();
    }
    for (size_t i; (i = next++) < samples.size();) {
      try {
        records[i] = run_episode(w->env, episode_spec(samples[i]), *w->detector, *w->stop, *w->policy, runner);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error.empty()) error = samples[i].id + ": " + e.what();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < thread_count; ++t) threads.emplace_back(worker, t);
  worker(0);
  for (auto& t : threads) t.join();
  if (!error.empty()) throw std::runtime_error(error);
  return records;
}

std::string report_json(const std::string& split, const EvaluationOptions& options,
                        const std::vector<EpisodeRecord>& records, const std::vector<int>& budgets) {
  nlohmann::ordered_json j;
  if (!options.method.empty()) j["method"] = options.method;
  j["split"] = split;
  j["policy"] = options.policy;
  j["detector"] = options.detector;
  j["stop"] = options.stop;
  j["stop_threshold"] = options.runner.stop_threshold;
  if (options.policy == "learned") {
    j["planner_actions"] = options.planner_actions;
    j["planner_temperature"] = options.planner_temperature;
  }
  if (options.policy == "cmp") j["planner_actions"] = options.planner_actions;
  if (options.test_epsilon >= 0.0) j["test_epsilon"] = options.test_epsilon;
  j["oracle_diagnostic"] = is_oracle_diagnostic(options.detector) || is_oracle_diagnostic(options.stop) ||
                           is_oracle_diagnostic(options.policy);
  if (!options.diagnostic.empty()) j["diagnostic"] = options.diagnostic;
  if (!options.world_overrides.empty()) j["world_overrides"] = options.world_overrides;
  j["episodes"] = records.size();
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const int T : budgets) {
    nlohmann::ordered_json at = nlohmann::ordered_json::object();
    const std::vector<std::string>& subsets = report_subsets();
    for (size_t i = 0; i < subsets.size(); ++i) {
      const std::string& subset = subsets[i];
      const Metrics m = compute_metrics(records, T, subset);
      if (m.episodes == 0 && i >= kSubsetsBeforeCategories) continue;  // a category without episodes (or an old log)
      nlohmann::ordered_json e;
      e["R"] = m.recall.value;
      e["MIoU"] = m.miou.value;
      e["MEL"] = m.mel.value;
      e["SPL"] = m.spl.value;
      e["stop_error_rate"] = m.stop_error_rate.value;
      e["R_ci"] = {m.recall.ci_low, m.recall.ci_high};
      e["MIoU_ci"] = {m.miou.ci_low, m.miou.ci_high};
      e["MEL_ci"] = {m.mel.ci_low, m.mel.ci_high};
      e["SPL_ci"] = {m.spl.ci_low, m.spl.ci_high};
      e["stop_error_rate_ci"] = {m.stop_error_rate.ci_low, m.stop_error_rate.ci_high};
      e["episodes"] = m.episodes;
      at[subset] = e;
    }
    metrics[std::to_string(T)] = at;
  }
  j["metrics"] = metrics;
  if (!options.model_files.empty()) {
    nlohmann::ordered_json models = nlohmann::ordered_json::object();
    for (const ModelFileRecord& m : options.model_files) models[m.role] = {{"path", m.path}, {"hash", m.hash}};
    j["models"] = models;
  }
  return j.dump(1) + "\n";
}

}  // namespace aos::benchmark
