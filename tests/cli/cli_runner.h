// Test helpers for driving the real `cagebake` binary (CAGEBAKE_BIN) from GoogleTest.
//
//  - runCagebake(): fork/exec the binary with arguments (and optional extra environment
//    variables), stdin from /dev/null, stdout and stderr captured through temporary files
//    created outside the test's working directory; returns the exit code and both streams.
//  - TempDir: a fresh mkdtemp directory, removed recursively on destruction.
//  - Small file and text helpers (write/read files, split lines, parse .xyz / OBJ 'v' lines).
#pragma once

#include <sys/resource.h>
#include <sys/types.h>

#include <array>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace cagebake_cli_test {

struct RunResult {
  int exitCode = -1;      // WEXITSTATUS, or 128 + signal number when the process was killed
  bool signaled = false;  // true when the process died from a signal (crash)
  std::string out;        // everything written to stdout
  std::string err;        // everything written to stderr

  // Human-readable summary for assertion messages.
  std::string describe() const;
};

// A resource limit the child sets on itself before exec (setrlimit, soft = hard = value), with
// SIGXFSZ at its default (kill), as a shell's `ulimit -f` leaves it: cagebake ignores it itself
// so that a write over RLIMIT_FSIZE fails with EFBIG, as on a full disk.
struct ChildLimit {
  int resource = -1;  // -1: none; else RLIMIT_FSIZE, RLIMIT_AS, ...
  rlim_t value = 0;
};

// Runs CAGEBAKE_BIN with `args` (argv[1..]). `env` entries ("NAME=value") are added to the
// inherited environment. Never throws for a non-zero exit; aborts the test on fork failure.
RunResult runCagebake(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                      ChildLimit limit = {});

// Path of the binary under test.
const char* cagebakeBinary();
// The shared data directory (may not exist).
const char* sharedDataDir();

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

  // Every entry below the directory (recursively, hidden files included), as paths
  // relative to it, e.g. {"cage.obj", "sub", "sub/x"}.
  std::set<std::string> entries() const;

 private:
  std::string path_;
};

// Runs a shell command line with stderr joined to stdout (popen): its exit status (-1 when it
// did not exit normally or could not start) and everything it printed.
std::pair<int, std::string> shellOutput(const std::string& command);

bool fileExists(const std::string& path);
void writeFile(const std::string& path, const std::string& contents);
std::string readFile(const std::string& path);
std::vector<std::string> splitLines(const std::string& text);  // drops one trailing empty line
bool startsWith(const std::string& s, const std::string& prefix);
bool containsNoCase(const std::string& haystack, const std::string& needle);

using Point = std::array<double, 3>;
// ".xyz" text: one "x y z" per non-empty line ('#' comments allowed).
std::vector<Point> parseXyz(const std::string& text);
// The 'v x y z' lines of an OBJ file, in order.
std::vector<Point> parseObjVertices(const std::string& text);

}  // namespace cagebake_cli_test
