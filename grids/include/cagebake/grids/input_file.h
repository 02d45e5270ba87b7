// The check every input file gets before it is read (docs/robustness.md).
#pragma once

#include <string>

namespace cagebake {

// Throws Error(ExitCode::NoInput, path, "cannot open: <system reason>") when `path` does not
// exist, is a directory ("cannot open: Is a directory") or cannot be opened for reading.
// Every reader calls it first: opening a directory succeeds on Linux and only the first read
// fails, which would otherwise surface as a parse error or an internal error.
void checkInputFile(const std::string& path);

}  // namespace cagebake
