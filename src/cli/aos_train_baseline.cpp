// aos_train_baseline: train one of the paper's competitors that is not an A2C planner
// (docs/baselines.md): --method dnn-rl (next-best-view labels from rendered look-aheads on
// train rooms, then the scorer's fit) or dqn (Q-learning with replay; --resume from its
// checkpoint). The A2C baselines (nav) train with aos_train_planner and their own config.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/cli/job.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/detect/detector_model.h"
#include "src/plan/planner_model.h"
#include "src/common/item_journal.h"
#include "src/common/output_lock.h"
#include "train/baselines/cmp_training.h"
#include "train/checkpoint_clock.h"
#include "train/baselines/dnn_rl_training.h"
#include "train/baselines/dqn_training.h"

int main(int argc, char** argv) {
  aos::cli::catch_preemption();  // SIGTERM from here on: a checkpoint and exit 0
  aos::dist::Session session(&argc, &argv);
  aos::cli::preemption_under_mpi();
  CLI::App app{"aos_train_baseline: train a competitor of the paper's Table 2 (docs/baselines.md)."};
  std::string method, benchmark_dir, config_path, detector_path = "models/detector.json", out;
  std::string benchmark_config_path = "configs/benchmark.yaml", labels_path;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool resume = false, pretrain = false;
  std::string init_path;
  double checkpoint_minutes = aos::train::kDefaultCheckpointSeconds / 60.0;
  app.add_option("--method", method, "The baseline: dnn-rl, dqn or cmp")->required();
  app.add_flag("--resume", resume, "Continue from <out>.ckpt (an error when it is missing or bad)");
  app.add_option("--checkpoint-minutes", checkpoint_minutes,
                 "dqn, cmp's A2C: write a checkpoint at least this often (default 5; 0: at every opportunity); the roll-outs and walks are journaled as each is done")
      ->check(CLI::Range(0.0, 1e6));
  app.add_flag("--pretrain", pretrain, "cmp: the imitation stage (DAgger on the A* expert)");
  app.add_option("--init", init_path, "cmp: the A2C stage, from this DAgger model (made with --pretrain)");
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark (its train split)")->required();
  app.add_option("--config", config_path, "Training config (default configs/baselines/<method>.yaml)");
  app.add_option("--detector-model", detector_path, "The learned detector (default models/detector.json)");
  app.add_option("--out", out, "Model file to write (default models/baselines/<method>.bin)");
  app.add_option("--benchmark-config", benchmark_config_path,
                 "cmp: the config the benchmark was made with, for the expert (default configs/benchmark.yaml)");
  app.add_option("--labels", labels_path,
                 "dnn-rl: label file, read when it exists (made with this config's labels settings and this "
                 "detector), else labelled and written, so that fits of several gammas share one labelling");
  app.add_option("--threads", threads, "Worker threads (results do not depend on it)")->check(CLI::Range(1, 256));
  CLI11_PARSE(app, argc, argv);
  try {
    // Under mpirun (docs/scaling.md) the environments (dqn) or walks (dnn-rl) are split
    // over the ranks; rank 0 alone prints and writes.
    const bool root = aos::dist::is_root();
    if (method != "dnn-rl" && method != "dqn" && method != "cmp") {
      throw aos::InputError("--method: unknown baseline '" + method + "' (dnn-rl, dqn, cmp)");
    }
    if (!labels_path.empty() && method != "dnn-rl") throw aos::InputError("--labels: applies to --method dnn-rl only");
    if ((pretrain || !init_path.empty()) && method != "cmp") throw aos::InputError("--pretrain, --init: apply to --method cmp only");
    if (method == "cmp" && pretrain == !init_path.empty()) {
      throw aos::InputError("--method cmp: give --pretrain (DAgger) or --init DAGGER_MODEL (A2C from it)");
    }
    const std::string stem = method == "dnn-rl" ? "dnn_rl" : method;
    if (config_path.empty()) config_path = "configs/baselines/" + stem + ".yaml";
    if (out.empty()) out = "models/baselines/" + stem + ".bin";
    if (root && std::filesystem::path(out).has_parent_path()) std::filesystem::create_directories(std::filesystem::path(out).parent_path());
    std::optional<aos::OutputLock> lock;  // one run writes OUT and OUT.ckpt
    if (root) lock.emplace(out);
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
      options.checkpoint_seconds = checkpoint_minutes * 60.0;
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
      if (!root) options.log = nullptr;
      if (root) {
        std::printf("cmp: config %s (hash %s), detector %s, %zu train samples, %d threads, %d ranks\n",
                    config_path.c_str(), options.config_hash.c_str(), detector_path.c_str(), train.size(), threads,
                    aos::dist::ranks());
      }
      std::fflush(stdout);
      const auto t0 = std::chrono::steady_clock::now();
      aos::plan::CmpModel model;
      std::unique_ptr<aos::ItemJournal> journal;  // DAgger's checkpoint: roll-outs and rounds
      if (pretrain) {
        if (root) journal = std::make_unique<aos::ItemJournal>(out + ".ckpt", aos::train::cmp_journal_key(options), resume);
        options.journal = journal.get();
        model = aos::train::train_cmp(config, bench, detector, train, options);
      } else {
        if (aos::dist::ranks() > 1) throw aos::InputError("--method cmp --init: the A2C stage runs on one process");
        const aos::plan::CmpModel init = aos::plan::load_cmp_model(init_path);
        if (init.config_hash != options.config_hash) {
          throw aos::InputError(init_path + ": made with another config (" + init.config_hash + ", " + config_path +
                                " is " + options.config_hash + ")");
        }
        if (init.detector_model_hash != options.detector_model_hash) {
          throw aos::InputError(init_path + ": made with another detector (" + init.detector_model_hash + ", " +
                                detector_path + " is " + options.detector_model_hash + ")");
        }
        if (init.env_steps != 0) throw aos::InputError(init_path + ": already trained by A2C (give the DAgger model)");
        aos::train::CmpA2cOptions a2c;
        a2c.threads = threads;
        a2c.seed = aos::mix_seed(config.seed, 0xA2C);
        a2c.checkpoint = out + ".ckpt";
        a2c.resume = resume;
        a2c.checkpoint_seconds = checkpoint_minutes * 60.0;
        a2c.detector_model_hash = options.detector_model_hash;
        a2c.log = options.log;
        model = aos::train::train_cmp_a2c(config.a2c, init, detector, train, a2c);
      }
      if (!root) return 0;
      aos::plan::save_cmp_model(out, model);
      std::printf("cmp: wrote %s (%zu parameters, %lld states, %lld A2C env steps, %.0f s)\n", out.c_str(),
                  model.parameters.size(), static_cast<long long>(model.states),
                  static_cast<long long>(model.env_steps),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (journal) std::printf("%s\n", journal->summary().c_str());
      journal.reset();
      std::filesystem::remove(out + ".ckpt");  // the run is complete
      return 0;
    }
    const aos::train::DnnRlConfig config = aos::train::load_dnn_rl_config(config_path);
    const std::string config_hash = aos::benchmark::hash_hex(config.canonical());
    if (root) std::printf("dnn-rl: config %s (hash %s), detector %s, %zu train samples, %d threads\n", config_path.c_str(),
                config_hash.c_str(), detector_path.c_str(), train.size(), threads);
    std::fflush(stdout);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string labels_hash = aos::benchmark::hash_hex(config.labels_canonical());
    const std::string detector_hash = aos::plan::file_hash(detector_path);
    std::vector<aos::train::NbvSample> samples;
    if (!labels_path.empty() && std::filesystem::exists(labels_path)) {
      samples = aos::train::load_nbv_labels(labels_path, labels_hash, detector_hash);
      if (!root) return 0;
      std::printf("dnn-rl labels: %zu states read from %s\n", samples.size(), labels_path.c_str());
    } else {
      // The walks' journal is the labelling's checkpoint: --resume walks only the others.
      std::unique_ptr<aos::ItemJournal> journal;
      if (root) journal = std::make_unique<aos::ItemJournal>(out + ".ckpt", aos::train::nbv_journal_key(config, detector_hash), resume);
      if (journal && journal->resumed() > 0) {
        std::printf("dnn-rl labels: resumed from %s (%zu walks)\n", journal->path().c_str(), journal->resumed());
      }
      samples = aos::train::label_next_best_views(config, detector, train, threads, [&](const std::string& line) {
        if (root) std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      }, journal.get());
      if (journal) std::printf("%s\n", journal->summary().c_str());
      const double label_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!root) return 0;  // the fit is rank 0's
      std::printf("dnn-rl labels: %zu states from %d walks in %.0f s (%.1f states/s, %lld env steps)\n", samples.size(),
                  config.episodes, label_s, samples.size() / label_s,
                  static_cast<long long>(samples.size()) * aos::train::DnnRlConfig::kEnvStepsPerState);
      if (!labels_path.empty()) {
        aos::train::save_nbv_labels(labels_path, samples, labels_hash, detector_hash);
        std::printf("dnn-rl labels: wrote %s\n", labels_path.c_str());
      }
    }
    std::fflush(stdout);
    aos::plan::NbvModel model = aos::train::fit_next_best_view(config, samples, [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    });
    model.config_hash = config_hash;
    model.detector_model_hash = detector_hash;
    aos::plan::save_nbv_model(out, model);
    std::filesystem::remove(out + ".ckpt");  // the run is complete (its labels: --labels)
    std::printf("dnn-rl: wrote %s (%zu parameters, %.0f s in all)\n", out.c_str(), model.parameters.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return 0;
  } catch (const aos::StopRequested& e) {
    return aos::cli::stopped_job(e);
  } catch (const aos::InputError& e) {
    return aos::cli::fail_job("aos_train_baseline", e, 2);
  } catch (const std::exception& e) {
    return aos::cli::fail_job("aos_train_baseline", e, 1);
  }
}
