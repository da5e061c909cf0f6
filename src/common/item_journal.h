#pragma once
// A checkpoint that grows (docs/formats.md, "Item journal"): the finished items of a long
// parallel phase (the DNN-RL labelling's walks, CMP's and the planner's roll-outs), each
// appended as it is done, so that a run killed at any moment loses only the items still in
// progress, and `--resume` does only the others. The results do not depend on which items
// came from the journal: each item is a pure function of its index.
//
//   8 bytes  magic "AOSJRNL2"
//   u64      key length n, then n bytes: what the items were made with (config and
//            detector hashes, the phase); a journal with another key is refused
//   records  u32 phase, u32 index, u64 length, u64 FNV-1a 64 of those 16 bytes,
//            length bytes, u64 FNV-1a 64 of the record's bytes before it
// Little-endian. A kill can leave a torn last record; opening the journal cuts it off.
// Every other fault (a header that fails its checksum anywhere, a record that fails its
// checksum before the end, another key, format 1) is refused.

#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace aos {

class ItemJournal {
 public:
  /// Opens `path` for `key`. resume: its records are read (a missing file is an error, a
  /// torn last record is cut off); else any old file is replaced by an empty journal.
  /// @throws InputError "PATH: problem" for a journal that is missing, of another key, or
  /// corrupted, and when it cannot be written.
  ItemJournal(std::filesystem::path path, std::string key, bool resume);
  ~ItemJournal();
  ItemJournal(const ItemJournal&) = delete;
  ItemJournal& operator=(const ItemJournal&) = delete;

  /// The item's bytes if the journal holds it, else nullptr. Thread-safe.
  const std::string* find(std::uint32_t phase, std::uint32_t index) const;
  /// Appends an item (written through to the file before it returns; thread-safe). An item
  /// already held is not written again. @throws InputError "PATH: cannot write: reason".
  void add(std::uint32_t phase, std::uint32_t index, const std::string& bytes);
  /// Items held (read on open and added since).
  std::size_t size() const;
  /// Items that were read when it was opened.
  std::size_t resumed() const { return resumed_; }
  const std::filesystem::path& path() const { return path_; }
  /// Seconds spent writing records.
  double write_seconds() const;
  /// "journal PATH: N items (R read back), X s of writes".
  std::string summary() const;

 private:
  std::filesystem::path path_;
  std::string key_;
  int fd_ = -1;
  std::size_t end_ = 0;  // bytes of whole records (and the header)
  std::string failure_;  // the write error that ended the journal, if any
  mutable std::mutex mutex_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> items_;
  std::size_t resumed_ = 0;
  double write_seconds_ = 0.0;
};

}  // namespace aos
