#pragma once
// One run per output (docs/reliability.md, "One run per output"): a training tool holds
// OUT.lock while it writes OUT and its checkpoint, so that a second run on the same --out
// (a restart begun before the stopped run wrote its last checkpoint, say) fails at once
// instead of both writing one checkpoint.

#include <filesystem>

namespace aos {

/// An exclusive flock(2) on `output` + ".lock", held until destruction. The kernel drops it
/// when the process ends, however it ends: a SIGKILL leaves the file, not the lock, and
/// the next run takes it. A normal end removes the file. Local file systems only (flock on
/// NFS depends on the mount).
class OutputLock {
 public:
  /// @throws InputError "OUT: another run is writing it (process PID holds OUT.lock); wait
  /// for it to end, or write elsewhere" when another process holds the lock ("a process"
  /// when the holder wrote no id), or "OUT.lock: cannot create: reason".
  explicit OutputLock(const std::filesystem::path& output);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace aos
