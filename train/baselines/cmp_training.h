#pragma once
// Training the CMP baseline (src/plan/cmp_policy.h; docs/baselines.md, "CMP"): imitation of
// the A* expert (the oracle teacher of the planner's pretraining) with DAgger, as CMP is
// trained. Round 0 walks the expert's own actions; each later round walks the student's
// (sampled from its softmax) while the teacher labels every visited pose with its next
// action; the fit (cross-entropy, Adam) runs over everything gathered so far after each
// round. The states are the student's own inputs (map crops, extras and the goal), never
// ground truth: the teacher only labels. Under mpirun the roll-outs of a round are dealt out
// to the ranks and every rank gathers all of them and fits the same bytes.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/benchmark/benchmark_config.h"
#include "src/benchmark/sample.h"
#include "src/common/item_journal.h"
#include "src/detect/detector_model.h"
#include "src/plan/cmp_policy.h"
#include "train/baselines/cmp_a2c.h"
#include "train/optimizer.h"

namespace aos::train {

struct CmpConfig {
  std::uint64_t seed = 20170428;
  double cell_m = 0.25;  ///< The map's cell (the move lattice's step).
  int size = 15;         ///< Cells along each crop's side (odd), at both scales.
  int scale = 3;         ///< The coarse crop's cell in fine cells (odd): 15 x 0.75 m = 11.25 m.
  int planes = 8;        ///< Value planes.
  int iterations = 10;   ///< Value iteration steps.
  int rounds = 3;        ///< DAgger rounds after the expert's round 0.
  int episodes = 600;    ///< Roll-outs per round, category-balanced train starts.
  int max_steps = 30;    ///< A roll-out's length at most (the evaluation's T).
  int epochs = 4;        ///< Passes over the data after each round.
  int batch = 64;
  OptimizerOptions optimizer = {"adam", 3e-3, 0.9, 0.999, 1e-8, 5.0};
  CmpA2cConfig a2c;      ///< The reinforcement stage after DAgger (aos_train_baseline --init).

  std::string canonical() const;
};

CmpConfig load_cmp_config(const std::filesystem::path& path);
/// @throws InputError "SOURCE: key 'x': problem".
CmpConfig parse_cmp_config(const std::string& text, const std::string& source);

struct CmpTrainingOptions {
  int threads = 2;
  std::string config_hash, detector_model_hash;
  /// One line per round and epoch.
  std::function<void(const std::string&)> log;
  /// The run's checkpoint (rank 0's; nullptr: none), keyed by cmp_journal_key: every
  /// roll-out as it is done and the fitted state after each round. A journal that holds
  /// some of them resumes the run to the uninterrupted run's bytes.
  ItemJournal* journal = nullptr;
};

std::string cmp_journal_key(const CmpTrainingOptions& options);

/// Trains on `train` (train-split samples; the teacher needs the benchmark's config).
/// Deterministic in the config whatever the threads.
plan::CmpModel train_cmp(const CmpConfig& config, const benchmark::BenchmarkConfig& benchmark,
                         std::shared_ptr<const detect::DetectorModel> detector,
                         const std::vector<benchmark::Sample>& train, const CmpTrainingOptions& options);

}  // namespace aos::train
