#include "src/common/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "src/common/error.h"

namespace aos {

namespace {

// Best effort: makes the rename itself durable (a crash of the machine, not only of the
// process, then keeps either the old or the new file).
void sync_folder(const std::filesystem::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// NAME.tmp.PID beside the output (docs/formats.md).
std::filesystem::path temporary_path(const std::filesystem::path& path) {
  return path.string() + ".tmp." + std::to_string(static_cast<long>(::getpid()));
}

// A kill between a temporary's write and its rename leaves NAME.tmp.PID behind. The next
// write of NAME removes those of processes that are gone, so that no temporary outlives a
// completed run (docs/reliability.md).
void remove_stale_temporaries(const std::filesystem::path& path) {
  const std::string prefix = path.filename().string() + ".tmp.";
  const std::filesystem::path folder = path.parent_path().empty() ? "." : path.parent_path();
  std::error_code error;
  for (std::filesystem::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno == EPERM) continue;  // ours, or alive
    std::error_code ignored;
    std::filesystem::remove(it->path(), ignored);
  }
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path) : path_(std::move(path)), temp_(temporary_path(path_)) {
  file_ = std::fopen(temp_.c_str(), "wb");
  if (file_ == nullptr) throw InputError(path_.string() + ": cannot write: " + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (file_ == nullptr) return;
  std::fclose(file_);
  std::error_code ignored;
  std::filesystem::remove(temp_, ignored);
}

void AtomicFileWriter::fail(int error_number) {
  if (file_ != nullptr) std::fclose(file_), file_ = nullptr;
  std::error_code ignored;
  std::filesystem::remove(temp_, ignored);
  throw InputError(path_.string() + ": cannot write: " + (error_number != 0 ? std::strerror(error_number) : "short write"));
}

void AtomicFileWriter::write(const void* data, std::size_t size) {
  AOS_DEMAND(file_ != nullptr);
  errno = 0;
  if (size > 0 && std::fwrite(data, 1, size, file_) != size) fail(errno);
}

void AtomicFileWriter::commit() {
  AOS_DEMAND(file_ != nullptr);
  errno = 0;
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) fail(errno);
  std::FILE* file = file_;
  file_ = nullptr;  // closed below whatever happens; fail() then only removes the temporary
  if (std::fclose(file) != 0) fail(errno);
  std::error_code error;
  std::filesystem::rename(temp_, path_, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temp_, ignored);
    throw InputError(path_.string() + ": cannot rename temporary file: " + error.message());
  }
  sync_folder(path_.parent_path());
  remove_stale_temporaries(path_);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicFileWriter writer(path);
  writer.write(contents);
  writer.commit();
}

void check_output_writable(const std::filesystem::path& path) {
  const std::filesystem::path temp = temporary_path(path);
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) throw InputError(path.string() + ": cannot write: " + std::strerror(errno));
  std::fclose(file);
  std::error_code ignored;
  std::filesystem::remove(temp, ignored);
  if (std::filesystem::is_directory(path, ignored)) throw InputError(path.string() + ": cannot write: is a folder");
}

void create_output_folder(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw InputError(dir.string() + ": cannot create folder: " + error.message());
  if (!std::filesystem::is_directory(dir, error)) throw InputError(dir.string() + ": cannot create folder: not a folder");
  check_output_writable(dir / ".aos_write_probe");
}

}  // namespace aos
