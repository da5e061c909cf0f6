// aos_make_benchmark: builds the AOS benchmark's samples (docs/benchmark.md).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <thread>

#include "src/benchmark/sample.h"
#include "src/cli/job.h"
#include "src/common/item_journal.h"
#include "src/common/distributed.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/output_lock.h"

namespace {
bool g_progress_open = false;  // a "\r" progress line is on stderr and needs a newline
}  // namespace

int main(int argc, char** argv) {
  aos::cli::catch_preemption();  // SIGTERM from here on: a checkpoint and exit 0
  aos::dist::Session session(&argc, &argv);
  aos::cli::preemption_under_mpi();
  CLI::App app{"aos_make_benchmark: generate the AOS samples (splits, start poses, oracle, difficulty)."};
  std::string config_path = "configs/benchmark.yaml", out;
  int limit = -1;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--config", config_path, "Benchmark YAML (default configs/benchmark.yaml)");
  app.add_option("--out", out, "Output folder for samples.jsonl and manifest.json")->required();
  app.add_option("--limit", limit, "At most N samples per split (a quick subset)");
  app.add_option("--threads", threads, "Worker threads (the output does not depend on it)");
  bool resume = false;
  app.add_flag("--resume", resume,
               "Continue from OUT/samples.jsonl.ckpt, the journal of the samples made so far (an error when it is "
               "missing or bad)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const aos::benchmark::BenchmarkConfig config = aos::benchmark::read_benchmark_config(config_path);
    aos::benchmark::GenerationOptions options;
    options.limit_per_split = limit;
    options.threads = threads;
    options.shard = aos::dist::rank();
    options.shards = aos::dist::ranks();
    const bool root = aos::dist::is_root();
    const auto t0 = std::chrono::steady_clock::now();
    // Rank 0 reports its own share's progress (the shares are dealt in turn, so alike).
    if (root) options.progress = [&](int done, int total) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = done / std::max(s, 1e-9);
      const int width = 30, filled = total ? width * done / total : width;
      std::fprintf(stderr, "\r[%s%s] %d/%d samples  %.1f/s  ETA %.0f s   ", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, total, rate,
                   rate > 0 ? (total - done) / rate : 0.0);
      g_progress_open = done != total;
      if (done == total) std::fprintf(stderr, "\n");
    };
    if (root) aos::create_output_folder(out);  // before the long run: a bad --out fails at once
    std::optional<aos::OutputLock> lock;  // one run writes DIR's samples and their journal
    if (root) lock.emplace(std::filesystem::path(out) / "samples.jsonl");
    // One process: every sample is journaled as it is made (the run's checkpoint), and
    // SIGTERM ends the run with what is made kept.
    const std::filesystem::path journal_path = std::filesystem::path(out) / "samples.jsonl.ckpt";
    std::unique_ptr<aos::ItemJournal> journal;
    if (aos::dist::ranks() == 1) {
        journal = std::make_unique<aos::ItemJournal>(journal_path, aos::benchmark::benchmark_journal_key(config, options), resume);
      if (journal->resumed() > 0) std::printf("resumed from %s (%zu samples)\n", journal_path.c_str(), journal->resumed());
      options.journal = journal.get();
    } else if (resume) {
      throw aos::InputError("--resume: applies to a run of one process (under mpirun each rank's share is not journaled)");
    }
    std::vector<std::string> mine;
    for (const auto& s : aos::benchmark::generate_samples(config, options)) {
      mine.push_back(aos::benchmark::sample_json_line(s));
    }
    // Rank 0 gathers every share back into the single-process order: the same bytes.
    const std::vector<std::string> all =
        aos::dist::gather_strided_to_root(mine, aos::benchmark::generated_sample_count(config, options));
    if (!root) return 0;
    std::string lines;
    for (const auto& line : all) lines += line + "\n";
    const auto samples = aos::benchmark::parse_samples(lines, "the gathered samples");
    aos::write_file_atomically(std::filesystem::path(out) / "samples.jsonl", lines);
    const std::string manifest = aos::benchmark::manifest_json(config, samples);
    aos::write_file_atomically(std::filesystem::path(out) / "manifest.json", manifest);
    std::string journal_line;
    if (journal) {  // the run is complete
      journal_line = journal->summary() + "\n";
      journal.reset();
      std::filesystem::remove(journal_path);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%zu samples in %.1f s (%d threads x %d ranks): %s/samples.jsonl, %s/manifest.json\n%s",
                samples.size(), seconds, threads, aos::dist::ranks(), out.c_str(), out.c_str(), manifest.c_str());
    std::printf("%s", journal_line.c_str());
    return 0;
  } catch (const aos::StopRequested& e) {
    if (g_progress_open) std::fprintf(stderr, "\n");
    return aos::cli::stopped_job(e);
  } catch (const aos::InputError& e) {
    if (g_progress_open) std::fprintf(stderr, "\n");
    return aos::cli::fail_job("aos_make_benchmark", e, 2);
  } catch (const std::exception& e) {
    return aos::cli::fail_job("aos_make_benchmark", e, 1);
  }
}
