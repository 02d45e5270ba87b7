// Numbers as text, independent of the process's locale.
//
// Every reader and writer of cagebake's text (meshes, point lists, CSV weights, bake metadata,
// JSON, messages) goes through these, never through strtod, printf("%g") or an iostream's
// operator<<, which follow LC_NUMERIC or the global C++ locale: in a host process that set a
// German locale those read "1.5" as 1 and write "1,5". The syntax here is always the C
// locale's: '.' as the decimal point, no digit grouping.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace cagebake {

// Parses the whole of `text` as a double, in the syntax std::strtod accepts in the C locale:
// an optional sign, decimal digits with an optional '.' and exponent, hexadecimal
// ("0x1.8p3"), "inf", "infinity", "nan", "nan(...)" (any case). No surrounding whitespace.
// Decimal input is correctly rounded (fast_float; strtod_l in the "C" locale for the rest).
// Out-of-range values come back as +-inf or as the underflowed value, as strtod returns them
// (the caller reports them as non-finite rather than as unparsable). Returns false, leaving
// `value` unspecified, when `text` is not entirely one number. Never throws.
bool parseDouble(std::string_view text, double& value);

// `value` as printf("%.*g", significantDigits, value) writes it in the C locale
// (significantDigits in 1..17; 17 round-trips every double exactly): "0.10000000000000001",
// "1e+300", "-0", "inf", "nan". Never throws but std::bad_alloc.
std::string formatDouble(double value, int significantDigits = 17);

// `value` as printf("%.*e", digitsAfterPoint, value) writes it in the C locale: "1.50e-03".
std::string formatScientific(double value, int digitsAfterPoint);

// Appends formatDouble(value, significantDigits) to `out` without a temporary string.
void appendDouble(std::string& out, double value, int significantDigits = 17);

// Appends `value` in decimal, no grouping.
void appendUnsigned(std::string& out, std::uint64_t value);

}  // namespace cagebake
