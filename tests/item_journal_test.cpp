// The item journal (src/common/item_journal.h): items survive a reopen, a torn last record
// (a kill mid-append) is cut off and the journal goes on from there, and a journal of other
// work, a corrupted one or a missing one is refused with one line naming the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "src/common/error.h"
#include "src/common/item_journal.h"
#include "src/common/text_file.h"

namespace aos {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("aos_journal_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string refusal(const fs::path& path, const std::string& key, bool resume) {
  try {
    ItemJournal j(path, key, resume);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(ItemJournal, ItemsSurviveAReopenFromEveryThread) {
  const fs::path path = scratch("a.journal");
  {
    ItemJournal j(path, "config c0ffee", false);
    std::vector<std::thread> pool;
    for (int t = 0; t < 4; ++t) {
      pool.emplace_back([&, t] {
        for (int i = t; i < 40; i += 4) j.add(1, static_cast<std::uint32_t>(i), std::string(static_cast<size_t>(i), 'a' + t));
      });
    }
    for (auto& t : pool) t.join();
    j.add(1, 3, "ignored: item 3 is held");
    EXPECT_EQ(j.size(), 40u);
  }
  ItemJournal j(path, "config c0ffee", true);
  EXPECT_EQ(j.resumed(), 40u);
  for (int i = 0; i < 40; ++i) {
    const std::string* item = j.find(1, static_cast<std::uint32_t>(i));
    ASSERT_NE(item, nullptr) << i;
    EXPECT_EQ(*item, std::string(static_cast<size_t>(i), 'a' + i % 4));
  }
  EXPECT_EQ(j.find(2, 0), nullptr);
  // Without --resume the journal starts afresh.
  ItemJournal fresh(path, "config c0ffee", false);
  EXPECT_EQ(fresh.size(), 0u);
}

TEST(ItemJournal, ATornLastRecordIsCutOffAtEveryLength) {
  const fs::path path = scratch("torn.journal");
  {
    ItemJournal j(path, "k", false);
    j.add(0, 0, "first item");
    j.add(0, 1, "second item");
  }
  const std::string whole = read_text_file(path);
  const size_t last_record = 8 + 8 + 1 + (4 + 4 + 8 + 8 + 10 + 8);
  // Every cut inside the second record (as a kill during its write leaves it).
  for (size_t cut = last_record; cut < whole.size(); ++cut) {
    write_bytes(path, whole.substr(0, cut));
    ItemJournal j(path, "k", true);
    EXPECT_EQ(j.resumed(), 1u) << cut;
    ASSERT_NE(j.find(0, 0), nullptr);
    EXPECT_EQ(j.find(0, 1), nullptr);
    j.add(0, 1, "second item");  // goes on after the cut
  }
  EXPECT_EQ(read_text_file(path), whole);
}

TEST(ItemJournal, RefusesOtherWorkCorruptionAndAMissingFile) {
  const fs::path path = scratch("r.journal");
  EXPECT_EQ(refusal(scratch("none.journal"), "k", true),
            scratch("none.journal").string() + ": no journal to resume from (run without --resume to start afresh)");
  {
    ItemJournal j(path, "labels 1234", false);
    j.add(0, 0, "walk zero");
    j.add(0, 1, "walk one");
  }
  EXPECT_EQ(refusal(path, "labels 9999", true),
            path.string() + ": made for other work (its key is not 'labels 9999'): start afresh without --resume");
  std::string bytes = read_text_file(path);
  std::string flipped = bytes;
  flipped[8 + 8 + 11 + 24 + 2] ^= 0x10;  // inside the first record's item
  write_bytes(path, flipped);
  EXPECT_EQ(refusal(path, "labels 1234", true),
            path.string() + ": record at byte 27 fails its checksum: the journal is corrupted");
  write_bytes(path, "AOSPCKP1 something else");
  EXPECT_EQ(refusal(path, "labels 1234", true),
            path.string() + ": not an item journal (it does not start with 'AOSJRNL2')");
  write_bytes(path, "AOSJRNL1" + bytes.substr(8));
  EXPECT_EQ(refusal(path, "labels 1234", true),
            path.string() + ": an item journal of format 1 (AOSJRNL1), which this build does not read: start afresh "
                            "without --resume");
  fs::remove_all(path.parent_path());
}

// A bit flipped in a record's length must not pass for a torn last record (which would
// drop every item after it without a word): the header's own checksum refuses it, in the
// middle of the journal and in its last record alike.
TEST(ItemJournal, AFlippedLengthIsRefusedNotTakenForATornRecord) {
  const fs::path path = scratch("len.journal");
  {
    ItemJournal j(path, "k", false);
    for (std::uint32_t i = 0; i < 3; ++i) j.add(0, i, "item number " + std::to_string(i));
  }
  const std::string whole = read_text_file(path);
  const size_t record = 4 + 4 + 8 + 8 + 13 + 8, first = 8 + 8 + 1;
  for (size_t r = 0; r < 3; ++r) {
    for (size_t byte = 0; byte < 8; ++byte) {
      std::string flipped = whole;
      flipped[first + r * record + 8 + byte] ^= 0x04;  // the length: larger or smaller, past the end or not
      write_bytes(path, flipped);
      EXPECT_EQ(refusal(path, "k", true), path.string() + ": the header of the record at byte " +
                                              std::to_string(first + r * record) +
                                              " fails its checksum: the journal is corrupted")
          << "record " << r << ", byte " << byte;
    }
  }
  write_bytes(path, whole);
  ItemJournal j(path, "k", true);
  EXPECT_EQ(j.resumed(), 3u);
  fs::remove_all(path.parent_path());
}

}  // namespace
}  // namespace aos
