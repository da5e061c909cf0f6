#include "src/common/text_file.h"

#include <fstream>
#include <sstream>

#include "src/common/error.h"

namespace aos {

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

}  // namespace aos
