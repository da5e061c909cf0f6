#pragma once
// Atomic output: a result file either appears complete or not at all.

#include <filesystem>
#include <string_view>

namespace aos {

/// Writes `contents` to `path` by writing `path.tmp.<pid>` in the same folder, flushing it
/// and renaming it over `path`. An interrupted run leaves no half-written `path`.
/// @throws InputError naming the path if the file cannot be written or renamed.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace aos
