// The item journal (src/common/item_journal.h), opened with --resume as every journaled
// tool opens its checkpoint. The first byte picks the mode: bit 0 puts the harness's own
// header (magic and key) in front of the rest, bit 1 recomputes each record's checksum, so
// that mutations reach the records instead of all stopping at the key or the checksums.
// Properties of a journal that opens: reopened, it holds the same items; an item added
// after it is there on the next open.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "src/common/fnv1a.h"
#include "src/common/item_journal.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

const std::string kKey = "fuzz: config 0123456789abcdef";

std::string header() {
  std::string h = "AOSJRNL2";
  const std::uint64_t n = kKey.size();
  h.append(reinterpret_cast<const char*>(&n), 8);
  return h + kKey;
}

// Rewrites each whole record's two checksums (its header's and its own) after `start`.
void fix_checksums(std::string& bytes, size_t start) {
  size_t at = start;
  while (bytes.size() - at >= 24) {
    std::uint64_t length = 0;
    std::memcpy(&length, bytes.data() + at + 8, 8);
    const std::uint64_t header_sum = aos::fnv1a_64(std::string_view(bytes).substr(at, 16));
    std::memcpy(bytes.data() + at + 16, &header_sum, 8);
    if (length > bytes.size() - at - 24 || bytes.size() - at - 24 - length < 8) return;
    const size_t end = at + 24 + length;
    const std::uint64_t sum = aos::fnv1a_64(std::string_view(bytes).substr(at, end - at));
    std::memcpy(bytes.data() + end, &sum, 8);
    at = end + 8;
  }
}

std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> items(const aos::ItemJournal& j) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> out;
  for (std::uint32_t phase = 0; phase < 4; ++phase) {
    for (std::uint32_t i = 0; i < 16; ++i) {
      if (const std::string* item = j.find(phase, i)) out[{phase, i}] = *item;
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::string bytes(aos::fuzz::as_text(data + 1, size - 1));
  if (data[0] & 1) bytes = header() + bytes;
  if (data[0] & 2) fix_checksums(bytes, (data[0] & 1) ? header().size() : 0);
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("aos_fuzz_journal_" + std::to_string(::getpid()));
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const std::string source = path.string();
  aos::fuzz::result_or_input_error(source, [&] {
    std::size_t held = 0;
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::string> first;
    {
      aos::ItemJournal j(path, kKey, true);
      held = j.size();
      first = items(j);
    }
    aos::ItemJournal again(path, kKey, true);
    aos::fuzz::require(again.size() == held && items(again) == first, "a reopened journal holds the same items");
    again.add(3, 15, "added");
    aos::ItemJournal third(path, kKey, true);
    const std::string* added = third.find(3, 15);
    aos::fuzz::require(added != nullptr && (held != third.size() || first.count({3, 15}) != 0),
                       "an added item is there on the next open");
  });
  return 0;
}
