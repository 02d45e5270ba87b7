// Shared by the libFuzzer harnesses: the input bytes as a file with a given extension (the
// readers take paths), one per process, rewritten for every input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace cagebake_fuzz {

inline std::string writeInput(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path = std::string(dir && *dir ? dir : "/tmp") + "/cagebake-fuzz-" + std::to_string(getpid()) + "." + extension;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace cagebake_fuzz
