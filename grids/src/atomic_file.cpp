#include "cagebake/grids/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sys/stat.h>

#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"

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

// Temporary files in flight (and directories created for outputs), for the signal handler:
// fixed slots (no allocation in the handler), a slot's path is written before its flag is
// raised: kFile or kDirectory.
constexpr int kSlots = 32;
constexpr std::size_t kPathBytes = 4096;
constexpr sig_atomic_t kFile = 1, kDirectory = 2;
char gPaths[kSlots][kPathBytes];
volatile sig_atomic_t gInUse[kSlots];
std::atomic<int> gNextSlot{0};

int registerTemporary(const std::string& path, sig_atomic_t kind = kFile) {
  if (path.size() >= kPathBytes) return -1;
  for (int tries = 0; tries < kSlots; ++tries) {
    const int slot = gNextSlot.fetch_add(1) % kSlots;
    if (gInUse[slot]) continue;
    std::memcpy(gPaths[slot], path.c_str(), path.size() + 1);
    std::atomic_signal_fence(std::memory_order_seq_cst);
    gInUse[slot] = kind;
    return slot;
  }
  return -1;  // more than kSlots outputs at once: that one is not cleaned up on a signal
}

void unregisterTemporary(int slot) {
  if (slot >= 0) gInUse[slot] = 0;
}

// Async-signal-safe: unlink and rmdir only (directories last, and only when empty).
void removeRegistered() {
  for (int slot = 0; slot < kSlots; ++slot)
    if (gInUse[slot] == kFile) unlink(gPaths[slot]);
  for (int slot = 0; slot < kSlots; ++slot)
    if (gInUse[slot] == kDirectory) rmdir(gPaths[slot]);
}

extern "C" void removeTemporariesAndDie(int sig) {
  removeRegistered();
  signal(sig, SIG_DFL);
  raise(sig);
}

}  // namespace

void removeTemporariesOnSignals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    struct sigaction action {};
    action.sa_handler = removeTemporariesAndDie;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    sigaction(sig, &action, nullptr);
  }
}

void removeTemporariesNow() { removeRegistered(); }

void checkOutputWritable(const std::string& target, const std::vector<std::string>& inputs) {
  const std::string dir = directoryOf(target);
  struct stat st {};
  if (stat(dir.c_str(), &st) != 0)
    throw Error(ExitCode::CannotCreate, target, "cannot write: directory '" + dir + "' does not exist");
  if (!S_ISDIR(st.st_mode)) throw Error(ExitCode::CannotCreate, target, "cannot write: '" + dir + "' is not a directory");
  if (access(dir.c_str(), W_OK) != 0)
    throw Error(ExitCode::CannotCreate, target, "cannot write: directory '" + dir + "' is not writable");
  // access() answers for permissions only (always yes for root): a read-only file system, or a
  // pseudo one like /proc, refuses the file itself. Create (and remove) one there before any
  // long work, so such an output fails at once rather than after the bake.
  {
    const std::string probe = dir + "/." + baseNameOf(target) + ".probe-" + std::to_string(getpid());
    const int slot = registerTemporary(probe);
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
    const int err = errno;
    if (fd >= 0) {
      ::close(fd);
      ::unlink(probe.c_str());
    }
    unregisterTemporary(slot);
    if (fd < 0 && err != EEXIST)
      throw Error(ExitCode::CannotCreate, target, std::string("cannot write in '") + dir + "': " + std::strerror(err));
  }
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
  slot_ = registerTemporary(temporary_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) std::remove(temporary_.c_str());
  unregisterTemporary(slot_);
}

void AtomicOutput::commit() {
  // Testing hook (docs/cli.md "Testing hooks"): hold the finished temporary file before the
  // rename, so a test can interrupt the process exactly then.
  double seconds = 0.0;
  if (const char* pause = std::getenv("CAGEBAKE_TEST_PAUSE_BEFORE_COMMIT"); pause && parseDouble(pause, seconds))
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
    throw Error(ExitCode::CannotCreate, target_, std::string("cannot write: ") + std::strerror(errno));
  committed_ = true;
  unregisterTemporary(slot_);
  slot_ = -1;
}

void writeFileAtomically(const std::string& path, std::string_view bytes, const std::string& failure) {
  AtomicOutput output(path);
  {
    std::ofstream file(output.temporaryPath(), std::ios::binary);
    if (!file) throw Error(ExitCode::CannotCreate, path, std::string("cannot create: ") + std::strerror(errno));
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    file.close();
    if (file.fail()) throw Error(ExitCode::CannotCreate, path, failure);
  }
  output.commit();
}

CreatedDirectory::CreatedDirectory(std::string path) : path_(std::move(path)) {
  slot_ = registerTemporary(path_, kDirectory);
}

CreatedDirectory::~CreatedDirectory() {
  unregisterTemporary(slot_);
  if (kept_) return;
  for (const std::string& file : files_) std::remove(file.c_str());
  rmdir(path_.c_str());
}

void CreatedDirectory::keep() {
  kept_ = true;
  unregisterTemporary(slot_);
  slot_ = -1;
}

}  // namespace cagebake
