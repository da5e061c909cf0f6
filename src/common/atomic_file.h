#pragma once
// Atomic output: a result file either appears complete or not at all.

#include <filesystem>
#include <string_view>

namespace aos {

/// Writes `contents` to `path` by writing `path.tmp.<pid>` in the same folder, flushing it
/// and renaming it over `path`. An interrupted run leaves no half-written `path`.
/// @throws InputError naming the path if the file cannot be written or renamed.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

/// Creates an output folder and its parents if missing.
/// @throws InputError "DIR: cannot create folder: reason" (read-only, a file in the way...).
void create_output_folder(const std::filesystem::path& dir);

/// Fails fast, before a long run, when `path` could not be written at the end: creates and
/// removes its temporary file. @throws InputError "PATH: cannot write: reason".
void check_output_writable(const std::filesystem::path& path);

}  // namespace aos
