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

// Installs handlers for SIGINT, SIGTERM, SIGHUP and SIGQUIT that remove every AtomicOutput
// temporary file still in flight and then die from the signal as before (exit status
// 128 + signal). Call once, early in main().
void removeTemporariesOnSignals();

// Throws CannotCreate when `target`'s directory is missing or not writable, or when `target`
// names one of `inputs` (it would be overwritten), before any work.
void checkOutputWritable(const std::string& target, const std::vector<std::string>& inputs = {});

}  // namespace cagebake
