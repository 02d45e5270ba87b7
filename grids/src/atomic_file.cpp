#include "cagebake/grids/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>

#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string baseNameOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

void checkOutputWritable(const std::string& target, const std::vector<std::string>& inputs) {
  const std::string dir = directoryOf(target);
  struct stat st {};
  if (stat(dir.c_str(), &st) != 0)
    throw Error(ExitCode::CannotCreate, target, "cannot write: directory '" + dir + "' does not exist");
  if (!S_ISDIR(st.st_mode)) throw Error(ExitCode::CannotCreate, target, "cannot write: '" + dir + "' is not a directory");
  if (access(dir.c_str(), W_OK) != 0)
    throw Error(ExitCode::CannotCreate, target, "cannot write: directory '" + dir + "' is not writable");
  if (stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw Error(ExitCode::CannotCreate, target, "cannot write: it is a directory");
    for (const std::string& input : inputs) {
      struct stat in {};
      if (stat(input.c_str(), &in) == 0 && in.st_dev == st.st_dev && in.st_ino == st.st_ino)
        throw Error(ExitCode::CannotCreate, target, "refusing to overwrite the input file " + input,
                    "choose another output path");
    }
  }
}

AtomicOutput::AtomicOutput(std::string target) : target_(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  temporary_ = directoryOf(target_) + "/." + baseNameOf(target_) + ".tmp-" + std::to_string(getpid()) + "-" +
               std::to_string(counter++);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) std::remove(temporary_.c_str());
}

void AtomicOutput::commit() {
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
    throw Error(ExitCode::CannotCreate, target_, std::string("cannot write: ") + std::strerror(errno));
  committed_ = true;
}

}  // namespace cagebake
