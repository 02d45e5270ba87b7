#include "cagebake/grids/input_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "cagebake/grids/error.h"

namespace cagebake {

void checkInputFile(const std::string& path) {
  const auto fail = [&](int error) {
    throw Error(ExitCode::NoInput, path, std::string("cannot open: ") + std::strerror(error));
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(errno);
  if (S_ISDIR(st.st_mode)) fail(EISDIR);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(errno);
}

}  // namespace cagebake
