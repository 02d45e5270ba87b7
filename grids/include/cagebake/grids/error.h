// Errors and exit codes shared by every cagebake library and the CLI.
//
// Every failure the user can cause is an Error carrying the documented exit code
// (docs/cli.md, shared conventions), the file it concerns, a one-line message and an
// optional hint. The CLI prints it as
//   cagebake: error: <file>: <message>
//   hint: <hint>
#pragma once

#include <stdexcept>
#include <string>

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
  Error(ExitCode code, std::string file, const std::string& message, std::string hint = {})
      : std::runtime_error(message), code_(code), file_(std::move(file)), hint_(std::move(hint)) {}

  ExitCode code() const { return code_; }
  const std::string& file() const { return file_; }
  const std::string& hint() const { return hint_; }

 private:
  ExitCode code_;
  std::string file_;
  std::string hint_;
};

}  // namespace cagebake
