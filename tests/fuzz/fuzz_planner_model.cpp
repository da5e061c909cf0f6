// The planner's binary containers: models (AOSPLNR1) and A2C checkpoints (AOSPCKP1),
// read as load_planner_model and the checkpoint's model part are. The checksum is
// recomputed over the mutated bytes half of the time, so that mutations reach the header
// and the arrays instead of all stopping at the checksum.
#include <cstring>

#include "src/common/fnv1a.h"
#include "src/plan/planner_model.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace aos::plan;
  if (size == 0) return 0;
  const bool checkpoint = data[0] & 1, fix_checksum = data[0] & 2;
  std::string bytes(aos::fuzz::as_text(data + 1, size - 1));
  if (fix_checksum && bytes.size() >= 8) {
    const std::uint64_t sum = aos::fnv1a_64(std::string_view(bytes).substr(0, bytes.size() - 8));
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  const std::string source = checkpoint ? "planner.bin.ckpt" : "planner.bin";
  aos::fuzz::result_or_input_error(source, [&] {
    if (!checkpoint) {
      const PlannerModel m = parse_planner_model(bytes, source);
      aos::fuzz::require(m.parameters.size() == static_cast<size_t>(planner_parameter_count(m.shape)),
                         "a model's parameters fit its shape");
      return;
    }
    const FloatArrayFile f = parse_float_array_file(bytes, source, "AOSPCKP1");
    if (!f.header.contains("model")) throw aos::InputError(source + ": no model");
    planner_model_from(f, f.header.at("model"), source);
  });
  return 0;
}
