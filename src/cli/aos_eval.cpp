// aos_eval: Algorithm 1 over a benchmark split; prints the paper's metrics as a markdown
// table, writes the JSON report and the per-episode log.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "src/benchmark/episode_figure.h"
#include "src/benchmark/episode_log.h"
#include "src/benchmark/evaluation.h"
#include "src/common/atomic_file.h"
#include "src/common/byte_buffer.h"
#include "src/cli/job.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/plan/methods.h"
#include "src/plan/model_files.h"
#include "src/plan/occlusion_map.h"
#include "src/plan/planner_model.h"

namespace {

// The paper's Figure 7 for the chosen episodes, and figures.json naming them.
void write_figures(const std::filesystem::path& dir, int count, int budget,
                   const std::vector<aos::benchmark::Sample>& samples,
                   const std::vector<aos::benchmark::EpisodeRecord>& records) {
  const std::vector<size_t> chosen = aos::benchmark::figure_episodes(records, count, budget);
  aos::benchmark::EpisodeFigureOptions figure;
  figure.budget = budget;
  nlohmann::ordered_json index;
  index["budget"] = budget;
  index["episodes"] = nlohmann::ordered_json::array();
  for (const size_t i : chosen) {
    const auto png = aos::benchmark::episode_figure_png(samples[i], records[i], figure);
    const std::string name = records[i].sample_id + ".png";
    aos::write_file_atomically(dir / name, std::string(png.begin(), png.end()));
    const aos::benchmark::EpisodeOutcome out = aos::benchmark::evaluate(records[i], budget);
    index["episodes"].push_back({{"sample_id", records[i].sample_id}, {"target", records[i].target},
                                 {"difficulty", records[i].difficulty}, {"success", out.success},
                                 {"steps", out.length}, {"png", name}});
  }
  aos::write_file_atomically(dir / "figures.json", index.dump(1) + "\n");
  std::fprintf(stderr, "aos_eval: drew %zu searches in %s\n", chosen.size(), dir.string().c_str());
}

// What the CNN planner looks at in the chosen episodes (occlusion maps), and
// occlusion.json naming them.
void write_occlusion_figures(const std::filesystem::path& dir, const aos::plan::PlannerModel& model, int count,
                             int budget, const std::vector<aos::benchmark::Sample>& samples,
                             const std::vector<aos::benchmark::EpisodeRecord>& records) {
  const std::vector<size_t> chosen = aos::benchmark::figure_episodes(records, count, budget);
  aos::plan::OcclusionFigureOptions figure;
  figure.budget = budget;
  nlohmann::ordered_json index;
  index["budget"] = budget;
  index["patch"] = figure.occlusion.patch, index["stride"] = figure.occlusion.stride;
  index["episodes"] = nlohmann::ordered_json::array();
  for (const size_t i : chosen) {
    const auto png = aos::plan::occlusion_figure_png(model, samples[i], records[i], figure);
    const std::string name = records[i].sample_id + "_occlusion.png";
    aos::write_file_atomically(dir / name, std::string(png.begin(), png.end()));
    const aos::benchmark::EpisodeOutcome out = aos::benchmark::evaluate(records[i], budget);
    index["episodes"].push_back({{"sample_id", records[i].sample_id}, {"target", records[i].target},
                                 {"success", out.success}, {"steps", out.length}, {"png", name}});
  }
  aos::write_file_atomically(dir / "occlusion.json", index.dump(1) + "\n");
  std::fprintf(stderr, "aos_eval: drew the occlusion maps of %zu searches in %s\n", chosen.size(), dir.string().c_str());
}

// What rank 0 gathers of an episode: the record, bit for bit (the episode log's JSON
// keeps a box's yaw, not its rotation matrix, so it does not round-trip exactly).
std::string record_bytes(const aos::benchmark::EpisodeRecord& r) {
  aos::ByteWriter w;
  w.put_string(r.sample_id), w.put_string(r.difficulty), w.put_string(r.target);
  w.put(r.oracle_length), w.put_plain(r.target_box);
  w.put(r.stop_step.has_value()), w.put(r.stop_step.value_or(0));
  w.put<std::uint64_t>(r.steps.size());
  for (const aos::benchmark::StepRecord& s : r.steps) {
    w.put(s.t), w.put(s.prediction.has_value());
    if (s.prediction) w.put_plain(*s.prediction);
    w.put(s.iou), w.put(s.confidence), w.put_string(s.action), w.put(s.collided), w.put(s.failed);
  }
  return w.take();
}

aos::benchmark::EpisodeRecord record_from_bytes(const std::string& bytes) {
  aos::ByteReader rd(bytes);
  aos::benchmark::EpisodeRecord r;
  r.sample_id = rd.get_string(), r.difficulty = rd.get_string(), r.target = rd.get_string();
  r.oracle_length = rd.get<int>();
  rd.get_plain(r.target_box);
  const bool stopped = rd.get<bool>();
  const int stop_step = rd.get<int>();
  if (stopped) r.stop_step = stop_step;
  r.steps.resize(rd.get<std::uint64_t>());
  for (aos::benchmark::StepRecord& s : r.steps) {
    s.t = rd.get<int>();
    if (rd.get<bool>()) {
      s.prediction.emplace();
      rd.get_plain(*s.prediction);
    }
    s.iou = rd.get<double>(), s.confidence = rd.get<double>(), s.action = rd.get_string();
    s.collided = rd.get<bool>(), s.failed = rd.get<bool>();
  }
  return r;
}

// Under mpirun the episodes are dealt out to the ranks in turn; rank 0 gathers the
// records back into the split's order (empty on the other ranks).
std::vector<aos::benchmark::EpisodeRecord> run_sharded(const std::vector<aos::benchmark::Sample>& samples,
                                                       const aos::benchmark::EvaluationOptions& options) {
  if (aos::dist::ranks() == 1) return aos::benchmark::run_samples(samples, options);
  std::vector<aos::benchmark::Sample> mine;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (aos::dist::is_mine_strided(static_cast<int>(i))) mine.push_back(samples[i]);
  }
  std::vector<std::string> bytes;
  for (const auto& r : aos::benchmark::run_samples(mine, options)) bytes.push_back(record_bytes(r));
  std::vector<aos::benchmark::EpisodeRecord> records;
  for (const std::string& b : aos::dist::gather_strided_to_root(bytes, static_cast<int>(samples.size()))) {
    records.push_back(record_from_bytes(b));
  }
  return records;
}

}  // namespace

int main(int argc, char** argv) {
  aos::dist::Session session(&argc, &argv);
  CLI::App app{"aos_eval: run a benchmark split through Algorithm 1 and report R@T, MIoU@T, MEL@T, SPL."};
  std::string benchmark_dir, split = "val", budgets_text = "10,20,30", report, episodes, searches, method_name,
      models_dir = "models", figures_dir, occlusion_dir;
  int figure_count = 6;
  double noise_multiplier = 1.0, actuation_noise = 0.0;
  bool by_category = false, list_methods = false, list_json = false, allow_detector_mismatch = false;
  aos::plan::AgentFiles files;
  std::string detector_model = files.detector_model.string(), planner_model = files.planner_model.string();
  std::string track_model = files.track_model.string();
  aos::benchmark::EvaluationOptions options;
  options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark");
  app.add_option("--split", split, "val or test (default val)")->check(CLI::IsMember({"train", "val", "test"}));
  app.add_option("--method", method_name,
                 "A row of the paper's tables by name (nd, ra, csasr, asr, nc-csasr, gt-csasr, oracle, lambda-1e-4, "
                 "...; --list-methods): sets policy, detector, stop and models");
  app.add_flag("--list-methods", list_methods, "Print every --method name, what it is and its model file, and stop");
  std::vector<std::string> verify;
  app.add_option("--verify-model", verify,
                 "FILE...: read each model file whole (kind, format, checksum, shape), print what it is, and stop "
                 "(exit 2 at the first bad one)");
  app.add_flag("--json", list_json, "--list-methods: as JSON (for scripts)");
  app.add_option("--models", models_dir, "--method: the folder of the shipped models (default models)");
  // Setting the parts by hand (exclusive with --method).
  const std::vector<std::string> by_hand = {"--policy", "--detector", "--stop", "--stop-threshold", "--detector-model",
                                            "--planner-model", "--track-model", "--planner-actions", "--planner-temperature",
                                            "--test-epsilon"};
  app.add_option("--policy", options.policy,
                 "none (ND: start view only), random, oracle (diagnostic), learned (an A2C planner: CSASR's and its "
                 "variants, Nav, TD-RL), frontier (frontier exploration), dnn-rl (next-best-view), dqn or cmp (map and "
                 "value iteration); the last four need --detector learned");
  app.add_option("--detector", options.detector, "gt (oracle diagnostic) or learned");
  app.add_option("--stop", options.stop,
                 "gt (oracle diagnostic), learned (needs --detector learned), tracked (the target tracked across "
                 "views, its fused box and the track controller; needs --detector learned) or policy (the "
                 "planner's stop action)");
  app.add_option("--stop-threshold", options.runner.stop_threshold,
                 "--stop learned or tracked: stop when the controller's predicted IoU exceeds this (default: 0.25, "
                 "the paper's; tracked: the track model's, chosen on val)");
  app.add_option("--detector-model", detector_model, "Learned detector model (default models/detector.json)");
  app.add_option("--planner-model", planner_model,
                 "Learned planner for --policy learned (default models/planner.bin); for --policy frontier its "
                 "settings (default the world's frontier.json, models/frontier.json or models/world2/frontier.json)");
  app.add_option("--track-model", track_model, "Track model for --stop tracked (default models/track.json)");
  app.add_option("--test-epsilon", options.test_epsilon,
                 "--policy dqn or dnn-rl: the loop breaker's probability of a random action (default: the model's)");
  app.add_option("--planner-actions", options.planner_actions,
                 "--policy learned or cmp: sample (a ~ pi, the paper's) or greedy (most likely action)")
      ->check(CLI::IsMember({"sample", "greedy"}));
  app.add_option("--planner-temperature", options.planner_temperature,
                 "--planner-actions sample: draw from softmax(logits / this) (default 1, the policy itself)");
  app.add_flag("--allow-detector-mismatch", allow_detector_mismatch,
               "Run a planner on a detector file it was not trained with (a diagnostic: the report says so)");
  app.add_option("--noise-multiplier", noise_multiplier,
                 "World 2 only: run with this sensor noise scale instead of the benchmark's (a robustness run; "
                 "the report records it)");
  app.add_option("--actuation-noise", actuation_noise,
                 "World 2 only: run with this LoCoBot actuation noise scale, 0..1, instead of the benchmark's");
  app.add_option("--T", budgets_text, "Budgets (default 10,20,30); episodes run to the largest");
  app.add_flag("--by-category", by_category, "Table rows per target category too (the JSON report always has them)");
  app.add_option("--out", report, "Write the JSON report here");
  app.add_option("--episodes", episodes, "Write the per-episode log (JSONL) here");
  app.add_option("--searches", searches,
                 "Write each episode's sample, target and actions alone (JSONL) here: the searches a track fit "
                 "replays (configs/track.yaml), a twentieth of the episode log's size");
  app.add_option("--threads", options.threads, "Worker threads (results do not depend on it)");
  app.add_option("--figures", figures_dir,
                 "Draw searches here (the paper's Figure 7): key frames with the predicted box and the top-down map, "
                 "one PNG per chosen episode, and figures.json naming them");
  app.add_option("--occlusion", occlusion_dir,
                 "A CNN planner (csasr-cnn): draw what it looks at here, the occlusion map of the action taken at "
                 "key steps of chosen searches, one PNG each, and occlusion.json naming them");
  app.add_option("--figure-episodes", figure_count,
                 "--figures, --occlusion: how many episodes (default 6 for --figures, 3 for --occlusion alone: a "
                 "successful search of each target category first)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (list_json && !list_methods) throw aos::InputError("--json: applies to --list-methods only");
    if (!verify.empty()) {
      for (const std::string& file : verify) {
        const std::string what = aos::plan::verify_model_file(file);
        std::cout << file << ": " << what << "\n";
      }
      return 0;
    }
    if (list_methods) {
      std::cout << (list_json ? aos::plan::method_listing_json(models_dir) : aos::plan::method_listing(models_dir));
      return 0;
    }
    if (benchmark_dir.empty()) throw aos::InputError("--benchmark: required (the folder made by aos_make_benchmark)");
    // The benchmark's world picks the shipped models (models/ or models/worldN/).
    auto all = aos::benchmark::read_samples(std::filesystem::path(benchmark_dir) / "samples.jsonl");
    const int world = all.empty() ? 1 : all.front().world.world;
    for (const char* flag : {"--noise-multiplier", "--actuation-noise"}) {
      if (app.count(flag) == 0) continue;
      if (world != 2) throw aos::InputError(std::string(flag) + ": applies to a world-2 benchmark only");
      const bool sensor = std::string(flag) == "--noise-multiplier";
      const double value = sensor ? noise_multiplier : actuation_noise;
      if (!(value >= 0.0) || (!sensor && value > 1.0)) {
        throw aos::InputError(std::string(flag) + ": must be " + (sensor ? ">= 0" : "in [0, 1]") + ", got " +
                              std::to_string(value));
      }
      for (auto& s : all) (sensor ? s.world.sensor.noise_multiplier : s.world.actuation.multiplier) = value;
      options.world_overrides += std::string(options.world_overrides.empty() ? "" : ", ") +
                                 (sensor ? "noise_multiplier " : "actuation_noise ") + aos::format_short(value);
    }
    if (!method_name.empty()) {
      for (const std::string& flag : by_hand) {
        if (app.count(flag) > 0) {
          throw aos::InputError("--method " + method_name + " sets the policy, detector, stop and models itself: drop " +
                                flag + " (or drop --method)");
        }
      }
      const aos::plan::Method& method = aos::plan::find_method(method_name);
      aos::plan::apply_method(method, &options);
      if (app.count("--models") == 0) models_dir = aos::plan::world_models_dir(world).string();
      files = aos::plan::method_files(method, models_dir);
      aos::plan::check_method_files(method, files, world, benchmark_dir);
    } else {
      if (app.count("--models") > 0) {
        throw aos::InputError("--models: applies to --method only (else --detector-model, --planner-model)");
      }
      files.detector_model = detector_model;
      files.planner_model = planner_model;
      files.track_model = track_model;
      // The frontier's model file is its settings, one per world.
      if (options.policy == "frontier" && app.count("--planner-model") == 0) {
        files.planner_model = aos::plan::world_models_dir(world) / "frontier.json";
      }
    }
    files.allow_detector_mismatch = allow_detector_mismatch;
    options.stop_threshold_set = app.count("--stop-threshold") > 0;
    files.world = world, files.benchmark = benchmark_dir;
    aos::benchmark::check_evaluation_options(options);
    const std::vector<int> budgets = aos::benchmark::parse_budgets(budgets_text);
    aos::plan::attach_learned_agent(files, &options);
    options.runner.max_steps = *std::max_element(budgets.begin(), budgets.end());
    std::vector<aos::benchmark::Sample> samples;
    for (const auto& s : all) {
      if (s.split == split) samples.push_back(s);
    }
    if (samples.empty()) throw aos::InputError(benchmark_dir + "/samples.jsonl: no samples in split '" + split + "'");
    // Before the run: an output that cannot be written fails now, not after it (rank 0
    // alone writes).
    const bool root = aos::dist::is_root();
    if (root && !report.empty()) aos::check_output_writable(report);
    if (root && !episodes.empty()) aos::check_output_writable(episodes);
    if (root && !searches.empty()) aos::check_output_writable(searches);
    if (app.count("--figure-episodes") > 0 && figures_dir.empty() && occlusion_dir.empty()) {
      throw aos::InputError("--figure-episodes: applies with --figures DIR or --occlusion DIR only");
    }
    if (app.count("--figure-episodes") == 0 && figures_dir.empty() && !occlusion_dir.empty()) figure_count = 3;
    std::optional<aos::plan::PlannerModel> occlusion_model;
    if (!occlusion_dir.empty()) {
      if (options.policy != "learned") {
        throw aos::InputError("--occlusion: needs a learned planner (--method csasr-cnn), not policy " + options.policy);
      }
      occlusion_model = aos::plan::load_planner_model(files.planner_model);
      if (occlusion_model->shape.image_channels <= 0 || occlusion_model->shape.target_images) {
        throw aos::InputError("--occlusion: " + files.planner_model.string() +
                              " has no CNN encoder over the camera image (--method csasr-cnn has)");
      }
      if (root) {
        std::filesystem::create_directories(occlusion_dir);
        aos::check_output_writable(std::filesystem::path(occlusion_dir) / "occlusion.json");
      }
    }
    if (figure_count < 1 || figure_count > 100) {
      throw aos::InputError("--figure-episodes: must be in 1..100, got " + std::to_string(figure_count));
    }
    if (root && !figures_dir.empty()) {
      std::filesystem::create_directories(figures_dir);
      aos::check_output_writable(std::filesystem::path(figures_dir) / "figures.json");
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto records = run_sharded(samples, options);
    if (!aos::dist::is_root()) return 0;  // rank 0 reports and writes
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool oracle_diagnostic = aos::benchmark::is_oracle_diagnostic(options.detector) ||
                            aos::benchmark::is_oracle_diagnostic(options.stop) ||
                            aos::benchmark::is_oracle_diagnostic(options.policy);
    const std::string method_text = options.method.empty() ? "" : "method " + options.method + ": ";
    const std::string ranks_text = aos::dist::ranks() == 1 ? "" : " on " + std::to_string(aos::dist::ranks()) + " ranks";
    const std::string mismatch_text = (options.diagnostic.empty() ? "" : "DIAGNOSTIC, " + options.diagnostic + "\n") +
                                      (options.world_overrides.empty() ? "" : "world 2 with " + options.world_overrides + "\n");
    std::printf("%ssplit %s, policy %s, detector %s, stop %s%s: %zu episodes in %.1f s%s\n%s\n%s", method_text.c_str(),
                split.c_str(), options.policy.c_str(), options.detector.c_str(), options.stop.c_str(),
                oracle_diagnostic ? " (ORACLE DIAGNOSTIC: reads ground truth)" : " (learned agent: no ground truth)",
                records.size(), seconds, ranks_text.c_str(), mismatch_text.c_str(),
                aos::benchmark::metrics_table(records, budgets, by_category).c_str());
    if (!report.empty()) {
      aos::write_file_atomically(report, aos::benchmark::report_json(split, options, records, budgets));
    }
    if (!figures_dir.empty()) write_figures(figures_dir, figure_count, budgets.back(), samples, records);
    if (occlusion_model) {
      write_occlusion_figures(occlusion_dir, *occlusion_model, figure_count, budgets.back(), samples, records);
    }
    if (!episodes.empty()) {
      std::string lines;
      for (const auto& r : records) lines += aos::benchmark::episode_json_line(r) + "\n";
      aos::write_file_atomically(episodes, lines);
    }
    if (!searches.empty()) {
      std::string lines;
      for (const auto& r : records) {
        nlohmann::ordered_json j;
        j["sample_id"] = r.sample_id, j["target"] = r.target, j["actions"] = nlohmann::ordered_json::array();
        for (const auto& s : r.steps) {
          if (!s.action.empty()) j["actions"].push_back(s.action);
        }
        lines += j.dump() + "\n";
      }
      aos::write_file_atomically(searches, lines);
    }
    return 0;
  } catch (const aos::InputError& e) {
    return aos::cli::fail_job("aos_eval", e, 2);
  } catch (const std::exception& e) {
    return aos::cli::fail_job("aos_eval", e, 1);
  }
}
