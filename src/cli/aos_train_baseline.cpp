// aos_train_baseline: train one of the paper's competitors that is not an A2C planner
// (docs/baselines.md): --method dnn-rl (next-best-view labels from rendered look-aheads on
// train rooms, then the scorer's fit) or dqn (Q-learning with replay; --resume from its
// checkpoint). The A2C baselines (nav) train with aos_train_planner and their own config.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/cli/job.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/detect/detector_model.h"
#include "src/plan/planner_model.h"
#include "train/baselines/cmp_training.h"
#include "train/baselines/dnn_rl_training.h"
#include "train/baselines/dqn_training.h"

int main(int argc, char** argv) {
  aos::dist::Session session(&argc, &argv);
  CLI::App app{"aos_train_baseline: train a competitor of the paper's Table 2 (docs/baselines.md)."};
  std::string method, benchmark_dir, config_path, detector_path = "models/detector.json", out;
  std::string benchmark_config_path = "configs/benchmark.yaml";
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool resume = false;
  app.add_option("--method", method, "The baseline: dnn-rl, dqn or cmp")->required();
  app.add_flag("--resume", resume, "dqn: continue from <out>.ckpt");
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark (its train split)")->required();
  app.add_option("--config", config_path, "Training config (default configs/baselines/<method>.yaml)");
  app.add_option("--detector-model", detector_path, "The learned detector (default models/detector.json)");
  app.add_option("--out", out, "Model file to write (default models/baselines/<method>.bin)");
  app.add_option("--benchmark-config", benchmark_config_path,
                 "cmp: the config the benchmark was made with, for the expert (default configs/benchmark.yaml)");
  app.add_option("--threads", threads, "Worker threads (results do not depend on it)")->check(CLI::Range(1, 256));
  CLI11_PARSE(app, argc, argv);
  try {
    // Under mpirun (docs/scaling.md) the environments (dqn) or walks (dnn-rl) are split
    // over the ranks; rank 0 alone prints and writes.
    const bool root = aos::dist::is_root();
    if (method != "dnn-rl" && method != "dqn" && method != "cmp") {
      throw aos::InputError("--method: unknown baseline '" + method + "' (dnn-rl, dqn, cmp)");
    }
    if (method == "cmp" && aos::dist::ranks() > 1) {
      throw aos::InputError("--method cmp trains on one process (its DAgger roll-outs are not split yet; docs/scaling.md)");
    }
    if (resume && method != "dqn") throw aos::InputError("--resume: applies to --method dqn only (dnn-rl takes minutes)");
    const std::string stem = method == "dnn-rl" ? "dnn_rl" : method;
    if (config_path.empty()) config_path = "configs/baselines/" + stem + ".yaml";
    if (out.empty()) out = "models/baselines/" + stem + ".bin";
    if (root && std::filesystem::path(out).has_parent_path()) std::filesystem::create_directories(std::filesystem::path(out).parent_path());
    auto detector = std::make_shared<const aos::detect::DetectorModel>(aos::detect::read_detector_model(detector_path));
    const std::filesystem::path samples_path = std::filesystem::path(benchmark_dir) / "samples.jsonl";
    std::vector<aos::benchmark::Sample> train;
    for (const auto& s : aos::benchmark::read_samples(samples_path)) {
      if (s.split == "train") train.push_back(s);
    }
    if (train.empty()) throw aos::InputError(samples_path.string() + ": no samples in split 'train'");
    aos::detect::check_model_world(*detector, detector_path, train.front().world.world, benchmark_dir);
    if (method == "dqn") {
      const aos::train::DqnConfig config = aos::train::load_dqn_config(config_path);
      aos::train::DqnTrainingOptions options;
      options.threads = threads;
      options.checkpoint = out + ".ckpt";
      options.resume = resume;
      options.config_hash = aos::benchmark::hash_hex(config.canonical());
      options.detector_model_hash = aos::plan::file_hash(detector_path);
      options.log = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      };
      if (root) std::printf("dqn: config %s (hash %s), detector %s, %zu train samples, %d threads%s\n", config_path.c_str(),
                  options.config_hash.c_str(), detector_path.c_str(), train.size(), threads, resume ? ", resuming" : "");
      std::fflush(stdout);
      const auto t0 = std::chrono::steady_clock::now();
      const aos::plan::DqnModel model = aos::train::train_dqn(config, detector, train, options);
      if (!root) return 0;
      aos::plan::save_dqn_model(out, model);
      std::printf("dqn: wrote %s (%zu parameters, %lld env steps, %.0f s)\n", out.c_str(), model.parameters.size(),
                  static_cast<long long>(model.env_steps),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return 0;
    }
    if (method == "cmp") {
      const aos::train::CmpConfig config = aos::train::load_cmp_config(config_path);
      const auto bench = aos::benchmark::read_benchmark_config(benchmark_config_path);
      aos::benchmark::check_made_with(benchmark_dir, bench, benchmark_config_path);
      aos::train::CmpTrainingOptions options;
      options.threads = threads;
      options.config_hash = aos::benchmark::hash_hex(config.canonical());
      options.detector_model_hash = aos::plan::file_hash(detector_path);
      options.log = [](const std::string& line) {
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      };
      std::printf("cmp: config %s (hash %s), detector %s, %zu train samples, %d threads\n", config_path.c_str(),
                  options.config_hash.c_str(), detector_path.c_str(), train.size(), threads);
      std::fflush(stdout);
      const auto t0 = std::chrono::steady_clock::now();
      const aos::plan::CmpModel model = aos::train::train_cmp(config, bench, detector, train, options);
      aos::plan::save_cmp_model(out, model);
      std::printf("cmp: wrote %s (%zu parameters, %lld states, %.0f s)\n", out.c_str(), model.parameters.size(),
                  static_cast<long long>(model.states),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return 0;
    }
    const aos::train::DnnRlConfig config = aos::train::load_dnn_rl_config(config_path);
    const std::string config_hash = aos::benchmark::hash_hex(config.canonical());
    if (root) std::printf("dnn-rl: config %s (hash %s), detector %s, %zu train samples, %d threads\n", config_path.c_str(),
                config_hash.c_str(), detector_path.c_str(), train.size(), threads);
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const auto samples = aos::train::label_next_best_views(config, detector, train, threads);
    const double label_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!root) return 0;  // the fit is rank 0's
    std::printf("dnn-rl labels: %zu states from %d walks in %.0f s (%.1f states/s)\n", samples.size(), config.episodes,
                label_s, samples.size() / label_s);
    std::fflush(stdout);
    aos::plan::NbvModel model = aos::train::fit_next_best_view(config, samples, [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    });
    model.config_hash = config_hash;
    model.detector_model_hash = aos::plan::file_hash(detector_path);
    aos::plan::save_nbv_model(out, model);
    std::printf("dnn-rl: wrote %s (%zu parameters, %.0f s in all)\n", out.c_str(), model.parameters.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return 0;
  } catch (const aos::InputError& e) {
    return aos::cli::fail_job("aos_train_baseline", e, 2);
  } catch (const std::exception& e) {
    return aos::cli::fail_job("aos_train_baseline", e, 1);
  }
}
