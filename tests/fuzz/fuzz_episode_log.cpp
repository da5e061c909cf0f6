// Episode logs as aos_iou --episodes reads them: parse, rescore exactly, tabulate the
// metrics at the paper's budgets; no NaN in the table.
#include "src/benchmark/episode_log.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::benchmark;
  aos::fuzz::result_or_input_error("episodes.jsonl", [&] {
    std::vector<EpisodeRecord> records = parse_episode_log(aos::fuzz::as_text(data, size), "episodes.jsonl");
    if (records.size() > 64) return;  // the exact rescoring is the slow part; keep inputs fast
    rescore_exact(records);
    const std::string table = metrics_table(records, {10, 30});
    aos::fuzz::require(table.find("nan") == std::string::npos, "no NaN in the metrics table");
  });
  return 0;
}
