// aos_iou / aos_eval --T budget lists ("10,30").
#include "src/benchmark/episode_log.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(aos::fuzz::as_text(data, size));
  aos::fuzz::result_or_input_error("--T", [&] {
    for (const int b : aos::benchmark::parse_budgets(text)) aos::fuzz::require(b >= 1, "budgets are positive");
  });
  return 0;
}
