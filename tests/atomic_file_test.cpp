// write_file_atomically and AtomicFileWriter (src/common/atomic_file.h): the file appears
// whole or not at all, and a write removes the temporaries that killed writers of the same
// file left behind, never those of a live process or of another file.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "src/common/atomic_file.h"
#include "src/common/error.h"
#include "src/common/text_file.h"

namespace aos {
namespace {

namespace fs = std::filesystem;

// The pid of a process that has ended (a child that exited and was reaped).
pid_t ended_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

TEST(AtomicFile, AWriteRemovesTheTemporariesOfEndedWritersOfTheSameFile) {
  const fs::path dir = fs::temp_directory_path() / ("aos_atomic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string dead = std::to_string(ended_pid());
  for (const std::string& name : std::vector<std::string>{"model.bin.tmp." + dead, "model.bin.tmp.1", "model.bin.tmp.x1",
                                                          "other.bin.tmp." + dead}) {
    std::ofstream(dir / name) << "left behind";
  }
  write_file_atomically(dir / "model.bin", "whole");
  EXPECT_EQ(read_text_file(dir / "model.bin"), "whole");
  EXPECT_FALSE(fs::exists(dir / ("model.bin.tmp." + dead)));  // its writer is gone
  EXPECT_TRUE(fs::exists(dir / "model.bin.tmp.1"));            // pid 1 is alive
  EXPECT_TRUE(fs::exists(dir / "model.bin.tmp.x1"));           // not a temporary's name
  EXPECT_TRUE(fs::exists(dir / ("other.bin.tmp." + dead)));    // another file's
  fs::remove_all(dir);
}

// A writer given up before commit() (an exception mid-checkpoint) leaves the last file as it
// was and no temporary; a committed one replaces it whole.
TEST(AtomicFile, AWriterGivenUpLeavesTheOldFileAndNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / ("aos_atomic_writer_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_file_atomically(dir / "ckpt.bin", "the last good one");
  {
    AtomicFileWriter writer(dir / "ckpt.bin");
    writer.write("half of a new ");
    EXPECT_TRUE(fs::exists(dir / ("ckpt.bin.tmp." + std::to_string(::getpid()))));
  }
  EXPECT_EQ(read_text_file(dir / "ckpt.bin"), "the last good one");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  {
    AtomicFileWriter writer(dir / "ckpt.bin");
    writer.write("a new ");
    writer.write(std::string_view("one"));
    writer.commit();
  }
  EXPECT_EQ(read_text_file(dir / "ckpt.bin"), "a new one");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, AnUnwritableFolderIsOneErrorNamingThePath) {
  try {
    AtomicFileWriter writer("/nonexistent_aos_folder/ckpt.bin");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent_aos_folder/ckpt.bin: cannot write: No such file or directory");
  }
}

}  // namespace
}  // namespace aos
