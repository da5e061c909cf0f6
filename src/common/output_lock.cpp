#include "src/common/output_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "src/common/error.h"

namespace aos {

namespace {

// "process PID" from the id the holder wrote into the lock file; "a process" when there is
// none (not written yet, or a holder other than an AOS tool, such as flock(1)).
std::string holder_of(int fd) {
  char text[24] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid = n > 0 ? std::string(text, static_cast<size_t>(n)) : "";
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  const bool digits = !pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos;
  return digits ? "process " + pid : "a process";
}

}  // namespace

OutputLock::OutputLock(const std::filesystem::path& output) : path_(output.string() + ".lock") {
  // A holder removes the file as it ends: the file locked must still be the one at the
  // path, or a third run could lock a fresh file beside a removed one still held.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(path_.string() + ": cannot create: " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = holder_of(fd);
      ::close(fd);
      if (error == EWOULDBLOCK) {
        throw InputError(output.string() + ": another run is writing it (" + holder + " holds " +
                         path_.string() + "); wait for it to end, or write elsewhere");
      }
      throw InputError(path_.string() + ": cannot lock: " + std::strerror(error));
    }
    struct stat held {}, at_path {};
    if (::fstat(fd, &held) == 0 && ::stat(path_.c_str(), &at_path) == 0 && held.st_ino == at_path.st_ino &&
        held.st_dev == at_path.st_dev) {
      // The pid is only for another run's message; the lock holds without it.
      const std::string pid = std::to_string(static_cast<long>(::getpid())) + "\n";
      [[maybe_unused]] const bool written =
          ::ftruncate(fd, 0) == 0 && ::pwrite(fd, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
      fd_ = fd;
      return;
    }
    ::close(fd);  // removed (or replaced) between open and flock: take the one there now
  }
  throw InputError(path_.string() + ": cannot lock: the file keeps being replaced");
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still held, so no other run holds the removed file
  ::close(fd_);
}

}  // namespace aos
