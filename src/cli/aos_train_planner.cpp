// aos_train_planner: train the cross-modal action planner (docs/planner.md): imitation of
// the Ipopt-viewpoint expert with --pretrain (behaviour cloning, then DAgger), or A2C with
// the cost-sensitive active search reward (from --init weights, or fresh ones).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/cli/job.h"
#include "src/common/distributed.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/output_lock.h"
#include "src/common/text_file.h"
#include "src/detect/detector_model.h"
#include "train/planner_config.h"
#include "train/planner_training.h"

namespace {

bool g_progress_line_open = false;  // a "\r" progress line is on stderr and needs a newline

std::vector<aos::benchmark::Sample> split_of(const std::vector<aos::benchmark::Sample>& all, const std::string& split,
                                            const std::string& source) {
  std::vector<aos::benchmark::Sample> out;
  for (const auto& s : all) {
    if (s.split == split) out.push_back(s);
  }
  if (out.empty()) throw aos::InputError(source + ": no samples in split '" + split + "'");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  aos::cli::catch_preemption();  // SIGTERM from here on: a checkpoint and exit 0
  aos::dist::Session session(&argc, &argv);
  aos::cli::preemption_under_mpi();
  CLI::App app{"aos_train_planner: train the planner by imitation (--pretrain) or A2C."};
  std::string benchmark_dir, config_path = "configs/planner.yaml", detector_path = "models/detector.json";
  std::string out = "models/planner.bin", init_path, benchmark_config_path = "configs/benchmark.yaml";
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool pretrain = false, resume = false;
  long long stop_after = -1, env_steps = -1;
  int limit = -1;
  double checkpoint_minutes = aos::train::kDefaultCheckpointSeconds / 60.0;
  std::string export_checkpoint;
  std::vector<std::string> compare;
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark");
  app.add_option("--compare-curves", compare,
                 "LABEL=CURVES.csv ...: draw these runs' learning curves in one PNG (--out) and stop");
  app.add_option("--export-checkpoint", export_checkpoint,
                 "Write the weights of this checkpoint (of a run still going, say) as the model --out, and stop");
  app.add_option("--config", config_path, "Training config (default configs/planner.yaml)");
  app.add_option("--detector-model", detector_path, "Learned detector (default models/detector.json)");
  app.add_option("--out", out, "Model file to write (default models/planner.bin); checkpoint and curves beside it");
  app.add_flag("--pretrain", pretrain, "Imitation: behaviour cloning of the Ipopt-viewpoint expert, then DAgger");
  app.add_option("--init", init_path, "Start from this planner model's weights");
  app.add_flag("--resume", resume, "Continue from <out>.ckpt (an error when it is missing or bad)");
  app.add_option("--checkpoint-minutes", checkpoint_minutes,
                 "Write an A2C checkpoint at least this often (default 5; 0: after every update)");
  app.add_option("--threads", threads, "Worker threads (the weights do not depend on it)");
  app.add_option("--benchmark-config", benchmark_config_path,
                 "With --pretrain: the config the benchmark was made with (default configs/benchmark.yaml, "
                 "configs/benchmark_world2.yaml for a world-2 benchmark)");
  app.add_option("--env-steps", env_steps, "Override a2c.env_steps (the budget)");
  app.add_option("--stop-after-updates", stop_after, "Stop after this many A2C updates (tests)");
  app.add_option("--limit", limit, "Use only this many train samples, spread over the split (tests, quick runs)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (!compare.empty()) {
      std::vector<std::pair<std::string, std::vector<aos::train::CurvePoint>>> runs;
      for (const std::string& item : compare) {
        const size_t eq = item.find('=');
        if (eq == std::string::npos) throw aos::InputError("--compare-curves: expected LABEL=FILE, got '" + item + "'");
        runs.emplace_back(item.substr(0, eq), aos::train::read_curves(item.substr(eq + 1)));
      }
      aos::train::write_comparison_plot(out, runs);
      std::printf("wrote %s (%zu runs)\n", out.c_str(), runs.size());
      return 0;
    }
    if (!export_checkpoint.empty()) {
      const aos::plan::PlannerModel model = aos::train::checkpoint_model(export_checkpoint);
      aos::plan::save_planner_model(out, model);
      std::printf("wrote %s (stage %s, %lld env steps, %lld imitation steps) from %s\n", out.c_str(), model.stage.c_str(),
                  static_cast<long long>(model.env_steps), static_cast<long long>(model.pretrain_steps),
                  export_checkpoint.c_str());
      return 0;
    }
    if (benchmark_dir.empty()) throw aos::InputError("--benchmark: required (the folder made by aos_make_benchmark)");
    if (threads < 1) throw aos::InputError("--threads: must be >= 1, got " + std::to_string(threads));
    aos::train::PlannerConfig config = aos::train::load_planner_config(config_path);
    if (env_steps >= 0) config.a2c.env_steps = env_steps;
    auto detector = std::make_shared<const aos::detect::DetectorModel>(aos::detect::read_detector_model(detector_path));
    const std::filesystem::path samples_path = std::filesystem::path(benchmark_dir) / "samples.jsonl";
    const auto all = aos::benchmark::read_samples(samples_path);
    if (!all.empty()) aos::detect::check_model_world(*detector, detector_path, all.front().world.world, benchmark_dir);
    auto train = split_of(all, "train", samples_path.string());
    if (limit > 0 && limit < static_cast<int>(train.size())) {
      std::vector<aos::benchmark::Sample> some;
      for (int k = 0; k < limit; ++k) some.push_back(train[static_cast<size_t>(k) * train.size() / limit]);
      train = some;
    }
    const auto val = split_of(all, "val", samples_path.string());
    aos::train::PlannerTrainingOptions options;
    options.out = out;
    const bool root = aos::dist::is_root();  // rank 0 alone prints and writes
    if (root) aos::check_output_writable(out);  // before training, not after it
    std::optional<aos::OutputLock> lock;  // one run writes OUT and OUT.ckpt
    if (root) lock.emplace(out);
    options.threads = threads;
    options.resume = resume;
    options.checkpoint_seconds = checkpoint_minutes * 60.0;
    options.detector_model_hash = aos::plan::file_hash(detector_path);
    options.stop_after_updates = stop_after;
    options.log = [](const std::string& line, bool progress) {
      if (progress) {
        std::fprintf(stderr, "\r%s   ", line.c_str());
        g_progress_line_open = true;
      } else {
        if (g_progress_line_open) std::fprintf(stderr, "\n");
        g_progress_line_open = false;
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      }
    };
    std::optional<aos::plan::PlannerModel> init;
    if (!init_path.empty()) {
      init = aos::plan::load_planner_model(init_path);
      if (init->detector_model_hash != options.detector_model_hash) {
        throw aos::InputError(init_path + ": field 'detector_model_hash': " + init->detector_model_hash +
                              ", but --detector-model " + detector_path + " hashes to " + options.detector_model_hash);
      }
    }
    if (root) {
      std::printf("config %s (hash %s), detector %s (hash %s), %zu train / %zu val samples, %d threads%s\n",
                  config_path.c_str(), aos::benchmark::hash_hex(config.canonical()).c_str(), detector_path.c_str(),
                  options.detector_model_hash.c_str(), train.size(), val.size(), threads,
                  aos::dist::ranks() == 1 ? "" : (" x " + std::to_string(aos::dist::ranks()) + " ranks").c_str());
    }
    aos::plan::PlannerModel model;
    if (pretrain) {
      if (app.count("--benchmark-config") == 0 && !all.empty() && all.front().world.world == 2) {
        benchmark_config_path = "configs/benchmark_world2.yaml";
      }
      const auto bench = aos::benchmark::read_benchmark_config(benchmark_config_path);
      aos::benchmark::check_made_with(benchmark_dir, bench, benchmark_config_path);
      model = aos::train::pretrain_planner(config, bench, detector, train, val, init ? &*init : nullptr, options);
    } else {
      model = aos::train::train_planner_a2c(config, detector, train, val, init ? &*init : nullptr, options);
      if (stop_after >= 0 && model.updates < (config.a2c.env_steps + config.a2c.envs * config.a2c.rollout - 1) /
                                                 (config.a2c.envs * config.a2c.rollout)) {
        if (root) std::printf("stopped after %lld updates (checkpoint %s)\n", static_cast<long long>(model.updates),
                    aos::train::checkpoint_path(out).string().c_str());
        return 0;
      }
    }
    if (!root) return 0;
    std::printf("wrote %s (stage %s, %lld env steps, %lld imitation steps), curves %s\n", out.c_str(),
                model.stage.c_str(), static_cast<long long>(model.env_steps),
                static_cast<long long>(model.pretrain_steps), aos::train::curves_csv_path(out).string().c_str());
    return 0;
  } catch (const aos::StopRequested& e) {
    if (g_progress_line_open) std::cerr << "\n";
    return aos::cli::stopped_job(e);
  } catch (const aos::InputError& e) {
    if (g_progress_line_open) std::cerr << "\n";
    return aos::cli::fail_job("aos_train_planner", e, 2);
  } catch (const std::exception& e) {
    if (g_progress_line_open) std::cerr << "\n";
    return aos::cli::fail_job("aos_train_planner", e, 1);
  }
}
