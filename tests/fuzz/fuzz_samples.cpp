// samples.jsonl: parse, then every sample written back and parsed again is the same line.
#include "src/benchmark/sample.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::benchmark;
  const std::string text(aos::fuzz::as_text(data, size));
  aos::fuzz::result_or_input_error("samples.jsonl", [&] {
    for (const Sample& s : parse_samples(text, "samples.jsonl")) {
      const std::string line = sample_json_line(s);
      const std::vector<Sample> again = parse_samples(line + "\n", "round trip");
      aos::fuzz::require(again.size() == 1 && sample_json_line(again[0]) == line, "a sample round-trips");
    }
  });
  return 0;
}
