#include "cagebake/grids/byte_size.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <cstdio>
#include <stdexcept>

#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"

namespace cagebake {

std::uint64_t parseBytes(const std::string& text, const std::string& option) {
  // The longest prefix that is a number (as std::stod took it), in the C locale's syntax.
  std::size_t used = 0;
  double value = 0.0;
  for (std::size_t n = std::min<std::size_t>(text.size(), 64); n > 0 && used == 0; --n)
    if (parseDouble(std::string_view(text).substr(0, n), value)) used = n;
  double scale = 1.0;
  const std::string unit = text.substr(used);
  if (unit.empty() || unit == "B") scale = 1.0;
  else if (unit == "K" || unit == "KiB") scale = 1024.0;
  else if (unit == "M" || unit == "MiB") scale = 1024.0 * 1024.0;
  else if (unit == "G" || unit == "GiB") scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T" || unit == "TiB") scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  else used = 0;
  if (used == 0 || !(value > 0.0) || !std::isfinite(value))
    throw Error(ExitCode::Usage, option, "'" + text + "' is not a size (examples: 800M, 2G)");
  // Converting a double at or above 2^64 to uint64 is undefined behaviour; sizes from 2^63
  // bytes (8 EiB) up are refused, below 1 byte too.
  const double bytes = value * scale;
  if (!(bytes < 9223372036854775808.0))
    throw Error(ExitCode::Usage, option, "'" + text + "' is too large (the limit must be below 2^63 bytes, 8 EiB)");
  if (bytes < 1.0) throw Error(ExitCode::Usage, option, "'" + text + "' is not a size (examples: 800M, 2G)");
  return static_cast<std::uint64_t>(bytes);
}

std::uint64_t defaultMemoryLimit() {
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || pageSize <= 0) return std::uint64_t(8) << 30;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize) / 4 * 3;
}

std::string formatBytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 4) {
    bytes /= 1024.0;
    ++u;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
  return buffer;
}

}  // namespace cagebake
