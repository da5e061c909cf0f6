#pragma once
// Every trained model file of AOS, checked whole (docs/formats.md): its kind from its first
// bytes, then the full reader of that kind (format version, checksum or schema, the
// parameter count against the shape). `aos_eval --verify-model` and `scripts/reproduce
// --train --resume` use it to trust a finished training's output before skipping it.

#include <filesystem>
#include <string>

namespace aos::plan {

/// One line on a good file: "KIND, config hash H, detector D[, ...]".
/// @throws InputError "PATH: problem" for a missing, unknown, truncated or corrupted file.
std::string verify_model_file(const std::filesystem::path& path);

}  // namespace aos::plan
