#include "cagebake/grids/number_text.h"

#include <fast_float/fast_float.h>
#include <locale.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <system_error>

namespace cagebake {
namespace {

// The "C" locale as a locale_t, made once (thread-safe static), for strtod_l.
locale_t cLocale() {
  static const locale_t c = newlocale(LC_ALL_MASK, "C", locale_t(0));
  return c;
}

// What fast_float does not take (a leading '+', hexadecimal, overflowed exponents it reports
// as errors): strtod_l in the C locale, so that the accepted syntax is exactly strtod's.
bool parseDoubleSlow(std::string_view text, double& value) {
  if (text.size() > 400) return false;
  char buffer[401];
  std::memcpy(buffer, text.data(), text.size());
  buffer[text.size()] = '\0';
  char* end = nullptr;
  value = strtod_l(buffer, &end, cLocale());
  return end == buffer + text.size();
}

}  // namespace

bool parseDouble(std::string_view text, double& value) {
  if (text.empty()) return false;
  const char* first = text.data();
  const char* last = first + text.size();
  const fast_float::from_chars_result r = fast_float::from_chars(first, last, value);
  if (r.ec == std::errc() && r.ptr == last) return true;
  return parseDoubleSlow(text, value);
}

void appendDouble(std::string& out, double value, int significantDigits) {
  char buffer[40];
  // std::to_chars with a precision is specified as printf's %.*g in the C locale.
  const std::to_chars_result r =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, significantDigits);
  out.append(buffer, r.ptr);
}

std::string formatDouble(double value, int significantDigits) {
  std::string out;
  appendDouble(out, value, significantDigits);
  return out;
}

std::string formatScientific(double value, int digitsAfterPoint) {
  char buffer[400];  // %.*e of the largest double with up to ~50 digits fits
  const std::to_chars_result r =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::scientific, digitsAfterPoint);
  return std::string(buffer, r.ptr);
}

void appendUnsigned(std::string& out, std::uint64_t value) {
  char buffer[24];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, r.ptr);
}

}  // namespace cagebake
