#include "src/common/item_journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "src/common/error.h"
#include "src/common/fnv1a.h"
#include "src/common/text_file.h"

namespace aos {

static_assert(std::endian::native == std::endian::little, "the journal is little-endian");

namespace {

constexpr std::string_view kMagic = "AOSJRNL2";
// Format 1 had no checksum of a record's header, so a bit flipped in a length field read
// as a torn last record and the items after it were silently dropped.
constexpr std::string_view kMagicFormat1 = "AOSJRNL1";

template <class T>
void put(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

template <class T>
bool get(std::string_view bytes, std::size_t& at, T& v) {
  if (bytes.size() - at < sizeof v) return false;
  std::memcpy(&v, bytes.data() + at, sizeof v);
  at += sizeof v;
  return true;
}

// Writes all of `bytes` at the end of the file, retrying short writes.
void write_all(int fd, std::string_view bytes, const std::filesystem::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(path.string() + ": cannot write: " + (n < 0 ? std::strerror(errno) : "short write"));
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

}  // namespace

ItemJournal::ItemJournal(std::filesystem::path path, std::string key, bool resume)
    : path_(std::move(path)), key_(std::move(key)) {
  const std::string source = path_.string();
  std::string header(kMagic);
  put<std::uint64_t>(header, key_.size());
  header += key_;
  std::size_t valid = header.size();
  if (resume) {
    std::error_code error;
    if (!std::filesystem::exists(path_, error)) {
      throw InputError(source + ": no journal to resume from (run without --resume to start afresh)");
    }
    const std::string bytes = read_text_file(path_);
    if (bytes.compare(0, kMagicFormat1.size(), kMagicFormat1) == 0) {
      throw InputError(source + ": an item journal of format 1 (" + std::string(kMagicFormat1) +
                       "), which this build does not read: start afresh without --resume");
    }
    if (bytes.size() < kMagic.size() || bytes.compare(0, kMagic.size(), kMagic) != 0) {
      throw InputError(source + ": not an item journal (it does not start with '" + std::string(kMagic) + "')");
    }
    if (bytes.size() < header.size() && header.compare(0, bytes.size(), bytes) == 0) {
      throw InputError(source + ": truncated inside its header (" + std::to_string(bytes.size()) + " bytes)");
    }
    if (bytes.size() < header.size() || bytes.compare(0, header.size(), header) != 0) {
      throw InputError(source + ": made for other work (its key is not '" + key_ + "'): start afresh without --resume");
    }
    std::size_t at = header.size();
    while (at < bytes.size()) {
      const std::size_t begin = at;
      std::uint32_t phase = 0, index = 0;
      std::uint64_t length = 0, header_sum = 0, stored = 0;
      if (!get(bytes, at, phase) || !get(bytes, at, index) || !get(bytes, at, length) || !get(bytes, at, header_sum)) {
        break;  // a torn last record, cut inside its header
      }
      // A kill cuts a record, it never changes its bytes: a whole header that fails its
      // checksum is corruption, wherever it is.
      if (fnv1a_64(std::string_view(bytes.data() + begin, 16)) != header_sum) {
        throw InputError(source + ": the header of the record at byte " + std::to_string(begin) +
                         " fails its checksum: the journal is corrupted");
      }
      if (length > bytes.size() - at) break;  // a torn last record, cut inside its item
      const std::string_view body(bytes.data() + at, length);
      at += length;
      if (!get(bytes, at, stored)) break;
      if (fnv1a_64(std::string_view(bytes.data() + begin, at - 8 - begin)) != stored) {
        if (at == bytes.size()) break;  // the last record, torn inside its bytes
        throw InputError(source + ": record at byte " + std::to_string(begin) +
                         " fails its checksum: the journal is corrupted");
      }
      items_.emplace(std::make_pair(phase, index), std::string(body));
      valid = at;
    }
    resumed_ = items_.size();
    end_ = valid;
    fd_ = ::open(path_.c_str(), O_WRONLY);
    if (fd_ < 0 || ::ftruncate(fd_, static_cast<off_t>(valid)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0) {
      const std::string reason = std::strerror(errno);
      if (fd_ >= 0) ::close(fd_);
      throw InputError(source + ": cannot write: " + reason);
    }
  } else {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) throw InputError(source + ": cannot write: " + std::strerror(errno));
    try {
      write_all(fd_, header, path_);
      end_ = header.size();
    } catch (...) {
      ::close(fd_);
      throw;
    }
  }
}

ItemJournal::~ItemJournal() {
  if (fd_ >= 0) ::close(fd_);
}

const std::string* ItemJournal::find(std::uint32_t phase, std::uint32_t index) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = items_.find({phase, index});
  return it == items_.end() ? nullptr : &it->second;  // map nodes do not move
}

void ItemJournal::add(std::uint32_t phase, std::uint32_t index, const std::string& bytes) {
  std::string record;
  record.reserve(bytes.size() + 32);
  put(record, phase), put(record, index), put<std::uint64_t>(record, bytes.size());
  put(record, fnv1a_64(record));  // the header's own checksum
  record += bytes;
  put(record, fnv1a_64(record));
  std::lock_guard<std::mutex> lock(mutex_);
  if (!failure_.empty()) throw InputError(failure_);
  if (items_.count({phase, index}) != 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    write_all(fd_, record, path_);
  } catch (const InputError& e) {
    // A full disk can leave part of the record: cut it off, so that the journal stays a
    // sequence of whole records, and refuse further items (the run is ending).
    failure_ = e.what();
    if (::ftruncate(fd_, static_cast<off_t>(end_)) == 0) ::lseek(fd_, 0, SEEK_END);
    throw;
  }
  end_ += record.size();
  write_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  items_.emplace(std::make_pair(phase, index), bytes);
}

std::size_t ItemJournal::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return items_.size();
}

double ItemJournal::write_seconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return write_seconds_;
}

std::string ItemJournal::summary() const {
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.2f", write_seconds());
  return "journal " + path_.string() + ": " + std::to_string(size()) + " items (" + std::to_string(resumed_) +
         " read back), " + seconds + " s of writes";
}

}  // namespace aos
