// aos_fit_detector: fit the learned 3D detector and stop controller on the train split's
// rooms (docs/detector.md), or evaluate a model on single views of a split (--evaluate), or
// fit the tracked stop's controller on a detector and a planner's logged searches (--track).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "src/benchmark/sample.h"
#include "src/common/atomic_file.h"
#include "src/cli/job.h"
#include "src/common/distributed.h"
#include "src/common/error.h"
#include "src/common/item_journal.h"
#include "src/common/output_lock.h"
#include "src/common/stop_signal.h"
#include "src/detect/detector_model.h"
#include "src/detect/track_model.h"
#include "src/plan/planner_model.h"
#include "train/detector_evaluation.h"
#include "train/detector_range.h"
#include "train/detector_training.h"
#include "train/track_training.h"

namespace {

// "\r[#####.....] 120/400 samples  3.1/s  ETA 90 s" on stderr.
class ProgressBar {
 public:
  void operator()(const std::string& stage, int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    if (stage != stage_) stage_ = stage, start_ = now, start_done_ = done;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0.1 ? (done - start_done_) / s : 0.0;
    const int width = 30, filled = total > 0 ? width * done / total : width;
    char eta[32] = "?";
    if (rate > 0) std::snprintf(eta, sizeof eta, "%.0f s", (total - done) / rate);
    std::fprintf(stderr, "\r%s [%s%s] %d/%d samples  %.1f/s  ETA %s   ", stage.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total, rate, eta);
    open_ = done != total;
    if (done == total) std::fprintf(stderr, "\n");
  }
  /// Ends an unfinished bar's line (before an error message).
  static void close() {
    if (open_) std::fprintf(stderr, "\n");
    open_ = false;
  }

 private:
  static inline bool open_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
  int start_done_ = 0;
};

// < 0: the benchmark's sensor noise; else world 2 at this noise_multiplier.
double g_noise_multiplier = -1.0;

std::vector<aos::benchmark::Sample> split_samples(const std::string& dir, const std::string& split, int limit) {
  const auto all = aos::benchmark::read_samples(std::filesystem::path(dir) / "samples.jsonl");
  std::vector<aos::benchmark::Sample> out;
  for (const auto& s : all) {
    if (s.split == split) out.push_back(s);
  }
  if (g_noise_multiplier >= 0.0) {
    if (!out.empty() && out.front().world.world != 2) throw aos::InputError("--noise-multiplier: applies to a world-2 benchmark only");
    for (auto& s : out) s.world.sensor.noise_multiplier = g_noise_multiplier;
  }
  if (out.empty()) throw aos::InputError(dir + "/samples.jsonl: no samples in split '" + split + "'");
  if (limit > 0 && limit < static_cast<int>(out.size())) {
    // Evenly spread over the split, so that a small limit still sees every room.
    std::vector<aos::benchmark::Sample> some;
    for (int k = 0; k < limit; ++k) some.push_back(out[static_cast<size_t>(k) * out.size() / limit]);
    out = some;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  aos::cli::catch_preemption();  // SIGTERM from here on: a checkpoint and exit 0
  aos::dist::Session session(&argc, &argv);
  aos::cli::preemption_under_mpi();
  CLI::App app{"aos_fit_detector: fit the learned detector and stop controller (Ceres), or evaluate one."};
  std::string benchmark_dir, config_path = "configs/detector.yaml", out = "models/detector.json";
  std::string model_path = "models/detector.json", split = "val", report, plot, views = "oracle";
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency())), limit = -1;
  bool evaluate = false, track = false, resume = false;
  app.add_option("--benchmark", benchmark_dir, "Folder made by aos_make_benchmark")->required();
  app.add_option("--config", config_path, "Fitting config (default configs/detector.yaml)");
  app.add_option("--out", out, "Model file to write (default models/detector.json)");
  app.add_option("--threads", threads, "Worker threads (the model does not depend on it)");
  app.add_option("--limit", limit, "Use only this many samples, spread over the split");
  app.add_option("--noise-multiplier", g_noise_multiplier,
                 "World 2 only: fit or evaluate at this sensor noise scale instead of the benchmark's (a sweep)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_flag("--resume", resume,
               "Continue a fit from <out>.ckpt, its journal of finished views and fits (an error when it is missing "
               "or bad)");
  app.add_flag("--evaluate", evaluate, "Evaluate --model on --split instead of fitting");
  app.add_flag("--track", track,
               "Fit the tracked stop (a track model, docs/detector.md) on --model and the searches its --config names "
               "(default config configs/track.yaml, default --out models/track.json)");
  app.add_option("--model", model_path, "Model to evaluate (default models/detector.json)");
  app.add_option("--split", split, "Split to evaluate: val (default) or test")->check(CLI::IsMember({"train", "val", "test"}));
  app.add_option("--report", report, "With --evaluate: write the JSON report here");
  app.add_option("--plot", plot, "With --evaluate --views oracle: write the calibration plot (PNG) here");
  app.add_option("--views", views,
                 "With --evaluate: oracle (each sample's oracle final view, default) or range (views along the "
                 "oracle's path, random walks and free poses facing the target, binned by distance)")
      ->check(CLI::IsMember({"oracle", "range"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    ProgressBar bar;
    if (resume && (evaluate || track)) throw aos::InputError("--resume: applies to a detector fit (not --evaluate or --track)");
    // --evaluate and --track keep no checkpoint: SIGTERM ends them as it ends any process.
    if (evaluate || track) aos::restore_default_stop_handler();
    const bool root = aos::dist::is_root();
    // --evaluate is one process's work; under mpirun rank 0 does it and the others leave.
    if (evaluate && !root) return 0;
    if (!evaluate && views != "oracle") throw aos::InputError("--views needs --evaluate");
    if (views == "range" && !plot.empty()) {
      throw aos::InputError("--plot draws the calibration of --views oracle; plot a range report with "
                            "python3 scripts/plot_detector_range.py REPORT.json OUT.png");
    }
    if (track) {
      if (evaluate) throw aos::InputError("--track and --evaluate: one at a time (a track model is measured by aos_eval --stop tracked)");
      if (!app.count("--config")) config_path = "configs/track.yaml";
      if (!app.count("--out")) out = "models/track.json";
      const aos::train::TrackFitConfig config = aos::train::load_track_fit_config(config_path);
      const aos::detect::DetectorModel detector = aos::detect::read_detector_model(model_path);
      const auto train = split_samples(benchmark_dir, "train", limit);
      aos::detect::check_model_world(detector, model_path, train.front().world.world, benchmark_dir);
      if (!root) return 0;  // one process's work
      aos::check_output_writable(out);
      const aos::OutputLock lock(out);
      aos::train::TrackFitOptions options;
      options.threads = threads;
      options.progress = [&](const std::string& stage, int d, int t) { bar(stage, d, t); };
      options.log = [](const std::string& line) { std::printf("%s\n", line.c_str()); std::fflush(stdout); };
      const auto t0 = std::chrono::steady_clock::now();
      const auto val = config.val_searches.empty() ? std::vector<aos::benchmark::Sample>{}
                                                   : split_samples(benchmark_dir, "val", limit);
      const aos::detect::TrackModel model =
          aos::train::fit_track_model(detector, aos::plan::file_hash(model_path), train, val, config, options);
      std::printf("fitted on %zu train samples in %.1f s\n", train.size(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      aos::write_file_atomically(out, aos::detect::track_model_json(model));
      std::printf("stop threshold %.3g%s\nwrote %s\n", model.stop_threshold,
                  config.val_searches.empty() ? " (no val searches to choose it on)" : " (chosen on val)", out.c_str());
      return 0;
    }
    if (evaluate && views == "range") {
      const aos::detect::DetectorModel model = aos::detect::read_detector_model(model_path);
      const auto samples = split_samples(benchmark_dir, split, limit);
      aos::detect::check_model_world(model, model_path, samples.front().world.world, benchmark_dir);
      if (!report.empty()) aos::check_output_writable(report);
      const aos::train::RangeViewOptions options;
      const auto t0 = std::chrono::steady_clock::now();
      const auto range = aos::train::evaluate_range_views(model, samples, options, threads,
                                                          [&](int d, int t) { bar("range", d, t); });
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto summary = aos::train::summarise_range(range, static_cast<int>(samples.size()));
      std::printf("model %s, split %s: %zu views of %zu samples in %.1f s\n\n%s", model_path.c_str(), split.c_str(),
                  range.size(), samples.size(), seconds, aos::train::range_table(summary).c_str());
      if (!report.empty()) {
        aos::write_file_atomically(report, aos::train::range_json(summary, options, split, model_path));
      }
      return 0;
    }
    if (evaluate) {
      const aos::detect::DetectorModel model = aos::detect::read_detector_model(model_path);
      const auto samples = split_samples(benchmark_dir, split, limit);
      aos::detect::check_model_world(model, model_path, samples.front().world.world, benchmark_dir);
      const auto t0 = std::chrono::steady_clock::now();
      const auto evaluation = aos::train::evaluate_detector(model, samples, threads, [&](int d, int t) { bar("evaluate", d, t); });
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("model %s, split %s: %zu oracle final views in %.1f s\n\n%s", model_path.c_str(), split.c_str(),
                  samples.size(), seconds, aos::train::evaluation_table(evaluation).c_str());
      if (!report.empty()) aos::write_file_atomically(report, aos::train::evaluation_json(evaluation, split, model_path));
      if (!plot.empty()) aos::train::write_calibration_plot(evaluation, plot);
      return 0;
    }
    const aos::train::DetectorFitConfig config = aos::train::load_detector_fit_config(config_path);
    const auto train = split_samples(benchmark_dir, "train", limit);
    aos::train::DetectorFitOptions options;
    options.threads = threads;
    // Under mpirun the views are rendered and labelled in shares; rank 0 reports and writes.
    if (root) {
      options.progress = [&](const std::string& stage, int d, int t) { bar(stage, d, t); };
      aos::check_output_writable(out);  // before the fit, not after it
      options.log = [](const std::string& line) { std::printf("%s\n", line.c_str()); std::fflush(stdout); };
    }
    // The fit's journal is its checkpoint: the views, the detections and the fits done so
    // far, and the fitted model (phase 5) before its val metrics.
    std::unique_ptr<aos::ItemJournal> journal;
    std::optional<aos::OutputLock> lock;  // one run writes OUT and OUT.ckpt
    if (root) {
      lock.emplace(out);
      journal = std::make_unique<aos::ItemJournal>(out + ".ckpt", aos::train::detector_journal_key(train, config), resume);
      if (journal->resumed() > 0) std::printf("resumed from %s (%zu items)\n", journal->path().c_str(), journal->resumed());
    }
    options.journal = journal.get();
    const auto t0 = std::chrono::steady_clock::now();
    aos::detect::DetectorModel model;
    if (const std::string* fitted = journal ? journal->find(5, 0) : nullptr) {
      model = aos::detect::parse_detector_model(*fitted, journal->path().string() + " (its fitted model)");
    } else {
      model = aos::train::fit_detector(train, config, options);
      if (journal) journal->add(5, 0, aos::detect::detector_model_json(model));
    }
    const double fit_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!root) return 0;
    std::printf("fitted on %zu train samples in %.1f s%s\n", train.size(), fit_seconds,
                aos::dist::ranks() == 1 ? "" : (" on " + std::to_string(aos::dist::ranks()) + " ranks").c_str());
    // Held-out numbers on the val split's rooms (never the test split).
    const auto val = split_samples(benchmark_dir, "val", limit > 0 ? std::max(30, limit / 4) : -1);
    const auto evaluation = aos::train::evaluate_detector(model, val, threads, [&](int d, int t) { bar("val", d, t); });
    model.metadata_json = aos::train::with_val_metrics(model.metadata_json, evaluation);
    std::printf("\nval (%zu oracle final views):\n%s", val.size(), aos::train::evaluation_table(evaluation).c_str());
    aos::write_file_atomically(out, aos::detect::detector_model_json(model));
    std::printf("%s\n", journal->summary().c_str());
    journal.reset();
    std::filesystem::remove(out + ".ckpt");  // the fit is complete
    std::printf("wrote %s\n", out.c_str());
    return 0;
  } catch (const aos::StopRequested& e) {
    ProgressBar::close();
    return aos::cli::stopped_job(e);
  } catch (const aos::InputError& e) {
    ProgressBar::close();
    return aos::cli::fail_job("aos_fit_detector", e, 2);
  } catch (const std::exception& e) {
    ProgressBar::close();
    return aos::cli::fail_job("aos_fit_detector", e, 1);
  }
}
