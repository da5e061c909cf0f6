// aos_iou: exact (or fast) 3D IoU of oriented boxes. See README "aos_iou" and
// docs/formats.md for the CSV layouts.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "geometry/box_iou.h"
#include "geometry/box_pair_csv.h"
#include "src/benchmark/episode_log.h"
#include "src/common/atomic_file.h"
#include "src/common/error.h"

namespace {

using aos::InputError;
using namespace aos::geometry;

struct Flags {
  std::string a, b, pairs, out, method = "exact", format = "boxes", episodes, budgets = "10,20,30";
  bool check = false, by_category = false;
};

// Re-scores an episode log with the exact IoU and prints the paper's metrics.
int run_episodes(const Flags& flags) {
  std::vector<aos::benchmark::EpisodeRecord> records = aos::benchmark::read_episode_log(flags.episodes);
  const std::vector<int> budgets = aos::benchmark::parse_budgets(flags.budgets);
  const int changed = aos::benchmark::rescore_exact(records);
  std::printf("episodes: %zu\nsteps_rescored_differently: %d\n\n%s", records.size(), changed,
              aos::benchmark::metrics_table(records, budgets, flags.by_category).c_str());
  return 0;
}

int run(const Flags& flags) {
  if (!flags.episodes.empty()) return run_episodes(flags);
  const IouMethod method = flags.method == "fast" ? IouMethod::kFast : IouMethod::kExact;
  if (!flags.a.empty()) {
    if (flags.format != "boxes") throw InputError("--format corners applies to --pairs only");
    if (!flags.out.empty()) throw InputError("--out applies to --pairs only");
    const OrientedBox a = parse_box_spec(flags.a, "--a");
    const OrientedBox b = parse_box_spec(flags.b, "--b");
    if (flags.check) {
      const double d = std::abs(box_iou_exact(a, b).iou - box_iou_fast(a, b).iou);
      std::printf("max_abs_difference: %s\n", aos::format_double(d).c_str());
      return 0;
    }
    std::printf("%s\n", aos::format_double(box_iou(a, b, method).iou).c_str());
    return 0;
  }
  const BoxCsvFormat format =
      flags.format == "corners" ? BoxCsvFormat::kCorners : BoxCsvFormat::kBoxes;
  const BoxPairTable table = read_box_pairs_csv(flags.pairs, format);
  if (!flags.out.empty()) aos::check_output_writable(flags.out);
  std::vector<IouResult> results;
  results.reserve(table.rows.size());
  double worst = 0.0;
  int worst_line = 0;
  for (const BoxPairRow& row : table.rows) {
    if (flags.check) {
      const IouResult exact = box_iou_exact(row.a, row.b);
      const double d = std::abs(exact.iou - box_iou_fast(row.a, row.b).iou);
      if (d > worst || worst_line == 0) worst = d, worst_line = row.line;
      results.push_back(method == IouMethod::kExact ? exact : box_iou_fast(row.a, row.b));
    } else {
      results.push_back(box_iou(row.a, row.b, method));
    }
  }
  const std::string csv = format_iou_csv(results);
  if (!flags.out.empty()) {
    aos::write_file_atomically(flags.out, csv);
  } else if (!flags.check) {
    std::fwrite(csv.data(), 1, csv.size(), stdout);
  }
  if (flags.check) {
    std::printf("pairs: %zu\nmax_abs_difference: %s\nworst_line: %d\n", table.rows.size(),
                aos::format_double(worst).c_str(), worst_line);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "aos_iou: 3D IoU of oriented boxes, exact (GMP rationals, correctly rounded) or fast "
      "(double).\nOne pair: --a and --b. Many: --pairs FILE.csv (see docs/formats.md)."};
  Flags flags;
  auto* a = app.add_option("--a", flags.a, "Box A: \"cx,cy,cz,sx,sy,sz,yaw\" or \"...,qw,qx,qy,qz\"");
  auto* b = app.add_option("--b", flags.b, "Box B, same layout as --a");
  auto* pairs = app.add_option("--pairs", flags.pairs, "CSV of box pairs (yaw, quaternion or corners header)");
  a->needs(b);
  b->needs(a);
  pairs->excludes(a)->excludes(b);
  app.add_option("--method", flags.method, "exact (default) or fast")
      ->check(CLI::IsMember({"exact", "fast"}));
  app.add_option("--format", flags.format, "boxes (default) or corners (pytorch3d order)")
      ->check(CLI::IsMember({"boxes", "corners"}));
  app.add_option("--out", flags.out, "Write iou,inter_volume,union_volume here (atomically)");
  app.add_flag("--check", flags.check, "Compute both methods and print the largest |exact - fast|");
  auto* episodes = app.add_option("--episodes", flags.episodes,
                                  "Re-score an episode log (JSONL, docs/formats.md) with the exact IoU");
  app.add_option("--T", flags.budgets, "Budgets for --episodes (default 10,20,30)");
  app.add_flag("--by-category", flags.by_category, "--episodes: table rows per target category too");
  episodes->excludes(a)->excludes(b)->excludes(pairs);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (flags.a.empty() && flags.pairs.empty() && flags.episodes.empty()) {
    std::cerr << "aos_iou: give --a and --b, --pairs FILE.csv or --episodes LOG.jsonl (see --help)\n";
    return 2;
  }
  try {
    return run(flags);
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
}
