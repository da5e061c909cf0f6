// The YAML configs: configs/benchmark.yaml, configs/detector.yaml and configs/planner.yaml
// (the first byte picks which reader). A config that parses must hash the same when
// parsed twice (its canonical text is a function of the YAML alone).
#include "src/benchmark/benchmark_config.h"
#include "train/detector_config.h"
#include "train/planner_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string yaml(aos::fuzz::as_text(data + 1, size - 1));
  switch (data[0] % 3) {
    case 0:
      aos::fuzz::result_or_input_error("benchmark.yaml", [&] {
        const auto a = aos::benchmark::parse_benchmark_config(yaml, "benchmark.yaml");
        aos::fuzz::require(a.canonical() == aos::benchmark::parse_benchmark_config(yaml, "again").canonical(),
                           "canonical text is deterministic");
      });
      break;
    case 1:
      aos::fuzz::result_or_input_error("detector.yaml", [&] {
        aos::train::parse_detector_fit_config(yaml, "detector.yaml");
      });
      break;
    default:
      aos::fuzz::result_or_input_error("planner.yaml", [&] {
        const auto a = aos::train::parse_planner_config(yaml, "planner.yaml");
        aos::fuzz::require(a.canonical() == aos::train::parse_planner_config(yaml, "again").canonical(),
                           "canonical text is deterministic");
      });
      break;
  }
  return 0;
}
