// aos_eval: Algorithm 1 over a benchmark split; prints the paper's metrics as a markdown
// table, writes the JSON report and the per-episode log.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "src/benchmark/episode_log.h"
#include "src/benchmark/evaluation.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/detect/detector.h"
#include "src/plan/planner_model.h"
#include "src/plan/planner_policy.h"

int main(int argc, char** argv) {
  CLI::App app{"aos_eval: run a benchmark split through Algorithm 1 and report R@T, MIoU@T, MEL@T, SPL."};
  std::string benchmark_dir, split = "val", budgets_text = "10,20,30", report, episodes;
  std::string detector_model = "models/detector.json", planner_model = "models/planner.bin";
  bool by_category = false;
  aos::benchmark::EvaluationOptions options;
  options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark")->required();
  app.add_option("--split", split, "val or test (default val)")->check(CLI::IsMember({"train", "val", "test"}));
  app.add_option("--policy", options.policy,
                 "none (ND: start view only), random, oracle (diagnostic) or learned (the trained planner)");
  app.add_option("--detector", options.detector, "gt (oracle diagnostic) or learned");
  app.add_option("--stop", options.stop,
                 "gt (oracle diagnostic), learned (needs --detector learned) or policy (the planner's stop action)");
  app.add_option("--stop-threshold", options.runner.stop_threshold,
                 "--stop learned: stop when the controller's predicted IoU exceeds this (default 0.25, the paper's)");
  app.add_option("--detector-model", detector_model, "Learned detector model (default models/detector.json)");
  app.add_option("--planner-model", planner_model, "Learned planner for --policy learned (default models/planner.bin)");
  app.add_option("--planner-actions", options.planner_actions, "sample (a ~ pi, the paper's) or greedy (most likely action)")
      ->check(CLI::IsMember({"sample", "greedy"}));
  app.add_option("--planner-temperature", options.planner_temperature,
                 "--planner-actions sample: draw from softmax(logits / this) (default 1, the policy itself)");
  app.add_option("--T", budgets_text, "Budgets (default 10,20,30); episodes run to the largest");
  app.add_flag("--by-category", by_category, "Table rows per target category too (the JSON report always has them)");
  app.add_option("--out", report, "Write the JSON report here");
  app.add_option("--episodes", episodes, "Write the per-episode log (JSONL) here");
  app.add_option("--threads", options.threads, "Worker threads (results do not depend on it)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    aos::benchmark::check_evaluation_options(options);
    const std::vector<int> budgets = aos::benchmark::parse_budgets(budgets_text);
    std::shared_ptr<const aos::detect::DetectorModel> model;
    if (options.detector == "learned" || options.stop == "learned" || options.policy == "learned") {
      model = std::make_shared<const aos::detect::DetectorModel>(aos::detect::read_detector_model(detector_model));
      options.make_learned = [model] {
        aos::detect::LearnedAgentParts parts = aos::detect::make_learned_detector_and_stop(model);
        return aos::benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop), nullptr};
      };
    }
    if (options.policy == "learned") {
      auto planner = std::make_shared<const aos::plan::PlannerModel>(aos::plan::load_planner_model(planner_model));
      const std::string detector_hash = aos::plan::file_hash(detector_model);
      if (planner->detector_model_hash != detector_hash) {
        throw aos::InputError(planner_model + ": field 'detector_model_hash': " + planner->detector_model_hash +
                              ", but --detector-model " + detector_model + " hashes to " + detector_hash +
                              " (the planner's features come from the detector it was trained with)");
      }
      if (options.stop == "policy" && !planner->stop_action) {
        throw aos::InputError("--stop policy: " + planner_model + " has no stop action (trained with stop_action: false)");
      }
      const aos::plan::ActionChoice choice{options.planner_actions == "greedy", options.planner_temperature};
      options.make_policy = [planner, model, choice] {
        return std::make_unique<aos::plan::PlannerPolicy>(planner, model, choice);
      };
      // Detector, controller and planner share one frame analysis per step.
      options.make_learned = [planner, model, choice] {
        auto shared = std::make_shared<aos::detect::ObjectDetector>(model);
        aos::detect::LearnedAgentParts parts = aos::detect::make_learned_detector_and_stop(model, shared);
        return aos::benchmark::AgentParts{std::move(parts.detector), std::move(parts.stop),
                                          std::make_unique<aos::plan::PlannerPolicy>(planner, shared, choice)};
      };
    }
    options.runner.max_steps = *std::max_element(budgets.begin(), budgets.end());
    const auto all = aos::benchmark::read_samples(std::filesystem::path(benchmark_dir) / "samples.jsonl");
    std::vector<aos::benchmark::Sample> samples;
    for (const auto& s : all) {
      if (s.split == split) samples.push_back(s);
    }
    if (samples.empty()) throw aos::InputError(benchmark_dir + "/samples.jsonl: no samples in split '" + split + "'");
    // Before the run: an output that cannot be written fails now, not after it.
    if (!report.empty()) aos::check_output_writable(report);
    if (!episodes.empty()) aos::check_output_writable(episodes);
    const auto t0 = std::chrono::steady_clock::now();
    const auto records = aos::benchmark::run_samples(samples, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool diagnostic = aos::benchmark::is_oracle_diagnostic(options.detector) ||
                            aos::benchmark::is_oracle_diagnostic(options.stop) ||
                            aos::benchmark::is_oracle_diagnostic(options.policy);
    std::printf("split %s, policy %s, detector %s, stop %s%s: %zu episodes in %.1f s\n\n%s", split.c_str(),
                options.policy.c_str(), options.detector.c_str(), options.stop.c_str(),
                diagnostic ? " (ORACLE DIAGNOSTIC: reads ground truth)" : " (learned agent: no ground truth)",
                records.size(), seconds,
                aos::benchmark::metrics_table(records, budgets, by_category).c_str());
    if (!report.empty()) {
      aos::write_file_atomically(report, aos::benchmark::report_json(split, options, records, budgets));
    }
    if (!episodes.empty()) {
      std::string lines;
      for (const auto& r : records) lines += aos::benchmark::episode_json_line(r) + "\n";
      aos::write_file_atomically(episodes, lines);
    }
    return 0;
  } catch (const aos::InputError& e) {
    std::cerr << "aos_eval: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "aos_eval: " << e.what() << "\n";
    return 1;
  }
}
