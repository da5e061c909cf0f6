// aos_sim's --start pose and --actions list (the first byte picks which).
#include <cmath>

#include "src/sim/agent.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view text = aos::fuzz::as_text(data + 1, size - 1);
  if (data[0] & 1) {
    aos::fuzz::result_or_input_error("--start", [&] {
      const aos::sim::AgentPose p = aos::sim::parse_pose_text(text, "--start");
      aos::fuzz::require(std::isfinite(p.x) && std::isfinite(p.z) && std::isfinite(p.yaw_deg), "a finite pose");
    });
  } else {
    aos::fuzz::result_or_input_error("--actions", [&] {
      const auto actions = aos::sim::parse_action_list(text, "--actions");
      aos::fuzz::require(actions.size() <= text.size(), "no more actions than characters");
    });
  }
  return 0;
}
