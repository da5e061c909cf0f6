#include "src/plan/model_files.h"

#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/detect/detector_model.h"
#include "src/detect/track_model.h"
#include "src/plan/cmp_policy.h"
#include "src/plan/dnn_rl_policy.h"
#include "src/plan/dqn_policy.h"
#include "src/plan/frontier_settings.h"
#include "src/plan/planner_model.h"

namespace aos::plan {

std::string verify_model_file(const std::filesystem::path& path) {
  const std::string bytes = read_text_file(path);
  const std::string source = path.string();
  const std::string magic = bytes.substr(0, 8);
  if (magic == "AOSPLNR1") {
    const PlannerModel m = parse_planner_model(bytes, source);
    return "planner model (stage " + m.stage + ", " + std::to_string(m.parameters.size()) + " parameters), config hash " +
           m.config_hash + ", detector " + m.detector_model_hash;
  }
  if (magic == std::string(kCmpModelMagic)) {
    const CmpModel m = load_cmp_model(path);
    return "CMP model (" + std::to_string(m.parameters.size()) + " parameters, " + std::to_string(m.env_steps) +
           " A2C env steps), config hash " + m.config_hash + ", detector " + m.detector_model_hash;
  }
  if (magic == "AOSNBV01") {
    const NbvModel m = load_nbv_model(path);
    return "DNN-RL model (" + std::to_string(m.parameters.size()) + " parameters), config hash " + m.config_hash +
           ", detector " + m.detector_model_hash;
  }
  if (magic == "AOSDQN01") {
    const DqnModel m = load_dqn_model(path);
    return "DQN model (" + std::to_string(m.parameters.size()) + " parameters, " + std::to_string(m.env_steps) +
           " env steps), config hash " + m.config_hash + ", detector " + m.detector_model_hash;
  }
  if (!bytes.empty() && bytes.front() == '{') {
    // The JSON models: frontier settings, a track model (which names its detector) and a
    // detector model.
    if (bytes.find("\"aos-frontier\"") != std::string::npos) {
      const FrontierSettings s = parse_frontier_settings(bytes, source);
      return "frontier settings (world " + std::to_string(s.world) + ")";
    }
    if (bytes.find("\"detector_hash\"") != std::string::npos) {
      const detect::TrackModel m = detect::parse_track_model(bytes, source);
      return "track model, config hash " + m.config_hash + ", detector " + m.detector_hash;
    }
    const detect::DetectorModel m = detect::parse_detector_model(bytes, source);
    return "detector model (world " + std::to_string(m.world) + "), config hash " + m.config_hash;
  }
  const std::string_view kind = float_array_file_kind(magic);
  if (!kind.empty()) throw InputError(source + ": a " + std::string(kind) + ", not a model");
  throw InputError(source + ": not an AOS model file (unknown first bytes)");
}

}  // namespace aos::plan
