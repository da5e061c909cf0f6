#pragma once
// Whole-file reads for the tools' inputs.

#include <filesystem>
#include <string>

namespace aos {

/// The file's bytes. @throws InputError "PATH: cannot open for reading".
std::string read_text_file(const std::filesystem::path& path);

}  // namespace aos
