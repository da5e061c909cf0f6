// OutputLock (src/common/output_lock.h): one run per output. A second holder is refused
// with the first's process id, a normal end removes the lock file, and a killed holder's
// lock is free at once although its file stays.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "src/common/error.h"
#include "src/common/output_lock.h"

namespace aos {
namespace {

namespace fs = std::filesystem;

class OutputLockTest : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("aos_output_lock_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

std::string error_of_locking(const fs::path& output) {
  try {
    OutputLock lock(output);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST_F(OutputLockTest, ASecondRunIsRefusedNamingTheHolderAndANormalEndFreesIt) {
  const fs::path out = dir / "planner.bin";
  {
    const OutputLock lock(out);
    EXPECT_EQ(lock.path(), dir / "planner.bin.lock");
    EXPECT_TRUE(fs::exists(lock.path()));
    // flock belongs to the open file, so a second open in this process is a second run.
    EXPECT_EQ(error_of_locking(out), out.string() + ": another run is writing it (process " +
                                         std::to_string(::getpid()) + " holds " + out.string() +
                                         ".lock); wait for it to end, or write elsewhere");
    EXPECT_EQ(error_of_locking(dir / "other.bin"), "(no error)");  // another output is free
  }
  EXPECT_FALSE(fs::exists(dir / "planner.bin.lock"));
  EXPECT_EQ(error_of_locking(out), "(no error)");
}

TEST_F(OutputLockTest, AKilledHoldersLockIsFreeAtOnce) {
  const fs::path out = dir / "planner.bin";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    const OutputLock lock(out);
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) ::_exit(3);
    ::pause();  // until the SIGKILL: no destructor runs
    ::_exit(0);
  }
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  EXPECT_NE(error_of_locking(out).find("(process " + std::to_string(child) + " holds"), std::string::npos)
      << error_of_locking(out);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(ready[0]), ::close(ready[1]);
  EXPECT_TRUE(fs::exists(dir / "planner.bin.lock"));  // left by the kill, but not held
  EXPECT_EQ(error_of_locking(out), "(no error)");
}

TEST_F(OutputLockTest, AFolderThatCannotHoldTheLockIsNamed) {
  const fs::path out = dir / "missing" / "planner.bin";
  EXPECT_EQ(error_of_locking(out), out.string() + ".lock: cannot create: No such file or directory");
}

}  // namespace
}  // namespace aos
