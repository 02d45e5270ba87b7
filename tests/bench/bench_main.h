// The benchmarks' main(): runs `run` and turns an escaping exception into one stderr line and an
// exit status (cagebake::Error: its own code, e.g. 65 for a bad cage; anything else: 70).
#pragma once

#include <cstdio>
#include <exception>

#include "cagebake/grids/error.h"

namespace cagebake::bench {

inline int guardedMain(const char* program, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const Error& e) {
    if (e.file().empty()) std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    else std::fprintf(stderr, "%s: error: %s: %s\n", program, e.file().c_str(), e.what());
    return int(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 70;
  }
}

}  // namespace cagebake::bench
