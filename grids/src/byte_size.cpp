#include "cagebake/grids/byte_size.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "cagebake/grids/error.h"

namespace cagebake {

std::uint64_t parseBytes(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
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
