// A benchmark folder's manifest.json.
#include "src/benchmark/sample.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(aos::fuzz::as_text(data, size));
  aos::fuzz::result_or_input_error("manifest.json", [&] {
    const aos::benchmark::Manifest m = aos::benchmark::parse_manifest(text, "manifest.json");
    aos::fuzz::require(m.format_version == 1 && m.samples >= 0, "a manifest that parses is version 1");
  });
  return 0;
}
