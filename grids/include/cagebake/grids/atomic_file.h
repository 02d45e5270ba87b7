// AtomicOutput: write a file completely or not at all.
//
// The data goes to a hidden temporary file in the target's directory, named
// ".<name>.tmp-<pid>-<n>" (<name> the target's file name, <n> a per-process counter), and is
// renamed over the target by commit(). If commit() is never reached (an exception, an
// early return) the destructor removes the temporary file, so no partial output is left.
// Errors are Error(ExitCode::CannotCreate, target, ...). With removeTemporariesOnSignals()
// installed, an interrupt (Ctrl-C, kill) removes the temporary too.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace cagebake {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::string target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& target() const { return target_; }
  const std::string& temporaryPath() const { return temporary_; }

  // Renames the temporary file over the target.
  void commit();

 private:
  std::string target_;
  std::string temporary_;
  bool committed_ = false;
  int slot_ = -1;  // in the signal handler's table of temporaries
};

// Writes `bytes` to `path` through an AtomicOutput, checking the stream after closing it:
// CannotCreate "cannot create: <reason>" when the temporary cannot be opened, `failure` when
// the write or the close fails (a full disk, a file-size limit); nothing is left behind.
void writeFileAtomically(const std::string& path, std::string_view bytes, const std::string& failure);

// A directory this run created for its outputs (verify --report DIR). Unless keep() is called,
// the destructor removes the files committed into it (add()) and then the directory; the signal
// handlers below remove it too when it is still empty. So a failed or interrupted run leaves no
// directory it created behind.
class CreatedDirectory {
 public:
  explicit CreatedDirectory(std::string path);
  ~CreatedDirectory();
  CreatedDirectory(const CreatedDirectory&) = delete;
  CreatedDirectory& operator=(const CreatedDirectory&) = delete;

  void add(std::string file) { files_.push_back(std::move(file)); }
  void keep();  // the outputs are complete

 private:
  std::string path_;
  std::vector<std::string> files_;
  bool kept_ = false;
  int slot_ = -1;
};

// Installs handlers for SIGINT, SIGTERM, SIGHUP and SIGQUIT that remove every AtomicOutput
// temporary file still in flight (and every empty CreatedDirectory) and then die from the
// signal as before (exit status 128 + signal). Call once, early in main().
void removeTemporariesOnSignals();
// The same removal, now, for a process about to end abnormally (std::terminate). Async-signal-safe.
void removeTemporariesNow();

// Throws CannotCreate when `target`'s directory is missing or not writable, or when `target`
// names one of `inputs` (it would be overwritten), before any work.
void checkOutputWritable(const std::string& target, const std::vector<std::string>& inputs = {});

}  // namespace cagebake
