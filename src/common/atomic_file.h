#pragma once
// Atomic output: a result file either appears complete or not at all.

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <string_view>

namespace aos {

/// Streams a file to `path.tmp.<pid>` and renames it over `path` on commit(), so that a large
/// checkpoint is never copied whole into memory to be written. Destroyed uncommitted (an
/// exception, a stop), it removes its temporary and leaves `path` as it was.
class AtomicFileWriter {
 public:
  /// @throws InputError "PATH: cannot write: reason".
  explicit AtomicFileWriter(std::filesystem::path path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  /// @throws InputError "PATH: cannot write: reason" (a full disk, a quota).
  void write(const void* data, std::size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  /// Flushes, syncs and renames. @throws InputError naming the path.
  void commit();

 private:
  [[noreturn]] void fail(int error_number);

  std::filesystem::path path_;
  std::filesystem::path temp_;
  std::FILE* file_ = nullptr;
};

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
