// Memory sizes as the CLI and the Python module take and print them ("--max-memory 2G").
#pragma once

#include <cstdint>
#include <string>

namespace cagebake {

// Parses "4096", "512K", "64M", "1.5G", "2T" (powers of 1024; "KiB" etc. too) into bytes.
// Throws Error(Usage, option, ...) for anything else, for 0 and below 1 byte, and from 2^63 up.
std::uint64_t parseBytes(const std::string& text, const std::string& option);
// The default memory limit: 75% of physical memory (8 GiB when it cannot be read).
std::uint64_t defaultMemoryLimit();
// "512 B", "1.5 KiB", "2.0 GiB".
std::string formatBytes(double bytes);

}  // namespace cagebake
