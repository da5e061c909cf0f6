#pragma once
// The frontier explorer's settings file (docs/baselines.md, "frontier"; docs/formats.md):
// the FrontierOptions chosen on one world's val split (scripts/tune-frontier), shipped
// beside that world's models as the row's model file (models/frontier.json,
// models/world2/frontier.json). JSON with a body checksum, like the detector's models.

#include <filesystem>
#include <string>

#include "src/plan/frontier_policy.h"

namespace aos::plan {

struct FrontierSettings {
  FrontierOptions options;
  int world = 1;          ///< The world whose val split they were chosen on.
  std::string chosen_on;  ///< How: the sweep and its figures, for the reader.
};

/// @throws InputError "SOURCE: ..." for text that is not a frontier settings file, a bad
/// checksum, a missing or unknown field, or a value out of range (naming the field).
FrontierSettings parse_frontier_settings(const std::string& text, const std::string& source);
/// @throws InputError as parse_frontier_settings, or for a file that cannot be read.
FrontierSettings read_frontier_settings(const std::filesystem::path& path);

/// The file's text: every option, the world, how they were chosen and the checksum.
std::string frontier_settings_json(const FrontierSettings& settings);

}  // namespace aos::plan
