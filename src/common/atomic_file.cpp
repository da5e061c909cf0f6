#include "src/common/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "src/common/error.h"

namespace aos {

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::filesystem::path temp =
      path.string() + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) {
    throw InputError(path.string() + ": cannot write: " + std::strerror(errno));
  }
  const size_t written = std::fwrite(contents.data(), 1, contents.size(), file);
  const bool ok = written == contents.size() && std::fflush(file) == 0 &&
                  ::fsync(::fileno(file)) == 0;
  const int saved_errno = errno;
  std::fclose(file);
  if (!ok) {
    std::filesystem::remove(temp);
    throw InputError(path.string() + ": cannot write: " + std::strerror(saved_errno));
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  if (error) {
    std::filesystem::remove(temp);
    throw InputError(path.string() + ": cannot rename temporary file: " + error.message());
  }
}

}  // namespace aos
