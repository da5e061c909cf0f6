// The learned detector's JSON model file: parse, then written back it parses to the same
// text (the writer keeps every float exact).
#include "src/detect/detector_model.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::detect;
  const std::string text(aos::fuzz::as_text(data, size));
  aos::fuzz::result_or_input_error("detector.json", [&] {
    const DetectorModel m = parse_detector_model(text, "detector.json");
    const std::string written = detector_model_json(m);
    aos::fuzz::require(detector_model_json(parse_detector_model(written, "round trip")) == written,
                       "a detector model round-trips");
  });
  return 0;
}
