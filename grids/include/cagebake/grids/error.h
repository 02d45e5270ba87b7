// Errors and exit codes shared by every cagebake library and the CLI.
//
// Every failure the user can cause is an Error carrying the documented exit code
// (docs/cli.md, shared conventions), the file it concerns, a one-line message and an
// optional hint. A library's hint says in words what would fix it, and names the options it is
// about (their names as the CLI spells them without the dashes: "max-memory"), so that each
// front end names them its own way. The CLI prints it as
//   cagebake: error: <file>: <message>
//   hint: <hint> (--<option>, ...)
#pragma once

#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace cagebake {

enum class ExitCode : int {
  Success = 0,
  CheckFailed = 1,   // the job ran but its result fails a check
  Usage = 64,        // unknown option, missing argument
  DataError = 65,    // bad input data (geometry, topology, corrupt or wrong-kind file)
  NoInput = 66,      // an input file is missing or unreadable
  Resources = 69,    // estimated memory or size exceeds the limit
  Internal = 70,     // a bug
  CannotCreate = 73  // an output file cannot be written
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, std::string file, const std::string& message, std::string hint = {},
        std::vector<std::string> options = {})
      : std::runtime_error(message), code_(code), file_(std::move(file)), hint_(std::move(hint)), options_(std::move(options)) {}

  ExitCode code() const { return code_; }
  const std::string& file() const { return file_; }
  const std::string& hint() const { return hint_; }
  const std::vector<std::string>& options() const { return options_; }  // the hint's options

 private:
  ExitCode code_;
  std::string file_;
  std::string hint_;
  std::vector<std::string> options_;
};

// True when a thread could not be started: std::system_error EAGAIN or ENOMEM (std::thread),
// or oneTBB's std::runtime_error "pthread_create has failed: ..." for a worker (under a tight
// address-space limit, `ulimit -v`). Readers pass it on rather than calling the file damaged.
inline bool isThreadStartFailure(const std::exception& e) {
  if (const auto* s = dynamic_cast<const std::system_error*>(&e))
    return s->code() == std::errc::resource_unavailable_try_again || s->code() == std::errc::not_enough_memory;
  return std::strstr(e.what(), "pthread_create") != nullptr;
}

// Out of memory or threads: the CLI's exit 69 ("out of memory"), not an internal error.
inline bool isOutOfResources(const std::exception& e) {
  return dynamic_cast<const std::bad_alloc*>(&e) != nullptr || isThreadStartFailure(e);
}

}  // namespace cagebake
