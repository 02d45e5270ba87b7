// Small helpers shared by the text mesh formats (.obj, .off, .xyz): reading a whole file,
// walking its lines, splitting them into whitespace-separated tokens, parsing numbers
// strictly, quoting a line for an error message, and formatting doubles with 17
// significant digits. Internal to cagebake_mesh_io.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <ostream>
#include <string>
#include <string_view>

#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"
#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// The whole file as bytes; NoInput (66) when it cannot be opened or read (or is a directory).
inline std::string readWholeFile(const std::string& path) {
  checkInputFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ExitCode::NoInput, path, std::string("cannot open: ") + std::strerror(errno));
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(ExitCode::NoInput, path, "read error");
  return data;
}

inline bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Walks `text` line by line. A line ends at '\n' (a preceding '\r' is dropped); the last
// line may lack the '\n'. Line numbers are 1-based.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}

  // The next line without its terminator, or false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++number_;
    return true;
  }
  std::size_t lineNumber() const { return number_; }
  std::size_t offset() const { return pos_; }  // bytes consumed so far

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

// `line` up to a '#' comment.
inline std::string_view withoutComment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

// Whitespace-separated tokens of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : line_(line) {}
  bool next(std::string_view& token) {
    while (pos_ < line_.size() && isBlank(line_[pos_])) ++pos_;
    if (pos_ >= line_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !isBlank(line_[pos_])) ++pos_;
    token = line_.substr(start, pos_ - start);
    return true;
  }
  bool atEnd() {
    while (pos_ < line_.size() && isBlank(line_[pos_])) ++pos_;
    return pos_ >= line_.size();
  }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

// A double from the whole token (std::strtod in the C locale's syntax: decimal, exponent,
// hexadecimal, "nan", "inf", "infinity"). Out-of-range values come back as +-inf or as the
// underflowed value, as strtod returns them, so that overflow is reported as a non-finite
// coordinate rather than as unparsable. False when the token is not entirely a number.
inline bool parseDouble(std::string_view token, double& value) {
  if (token.empty() || token.size() > 400) return false;
  char buffer[401];
  std::memcpy(buffer, token.data(), token.size());
  buffer[token.size()] = '\0';
  char* end = nullptr;
  errno = 0;
  value = std::strtod(buffer, &end);
  return end == buffer + token.size();
}

// True when `v` is finite once rounded to float (PLY and STL coordinates are single precision):
// 1e39 parses as a finite double but overflows a float.
inline bool isFiniteAsFloat(double v) { return std::fabs(v) <= double(std::numeric_limits<float>::max()); }

// A decimal integer (optional sign) from the whole token; magnitudes above 2^62 are refused
// as unparsable (no file can hold that many vertices).
inline bool parseInteger(std::string_view token, std::int64_t& value) {
  std::size_t i = 0;
  bool negative = false;
  if (i < token.size() && (token[i] == '+' || token[i] == '-')) negative = token[i++] == '-';
  if (i >= token.size()) return false;
  std::uint64_t v = 0;
  for (; i < token.size(); ++i) {
    const char c = token[i];
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<unsigned>(c - '0');
    if (v > (std::uint64_t(1) << 62)) return false;
  }
  value = negative ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
  return true;
}

// `line` as it can appear in a one-line message: at most `limit` characters, bytes outside
// printable ASCII written as \xNN, "..." when cut.
inline std::string quoteLine(std::string_view line, std::size_t limit = 60) {
  std::string out;
  std::size_t i = 0;
  for (; i < line.size() && out.size() < limit; ++i) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'') {
      out.push_back(static_cast<char>(c));
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  if (i < line.size()) out += "...";
  return "'" + out + "'";
}

// Appends `v` with 17 significant digits (%.17g: every double round-trips exactly).
inline void appendDouble(std::string& out, double v) {
  char buffer[32];
  const int n = std::snprintf(buffer, sizeof buffer, "%.17g", v);
  out.append(buffer, static_cast<std::size_t>(n));
}

inline void appendUnsigned(std::string& out, std::uint64_t v) {
  char buffer[24];
  const int n = std::snprintf(buffer, sizeof buffer, "%llu", static_cast<unsigned long long>(v));
  out.append(buffer, static_cast<std::size_t>(n));
}

// Writes `chunk` to `out` once it holds about 1 MiB, then clears it.
inline void flushChunk(std::ostream& out, std::string& chunk, bool force = false) {
  if (force || chunk.size() >= (1u << 20)) {
    out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    chunk.clear();
  }
}

// Appends "x y z\n" with appendDouble.
inline void appendPoint(std::string& out, const Vec3& p) {
  appendDouble(out, p.x);
  out += ' ';
  appendDouble(out, p.y);
  out += ' ';
  appendDouble(out, p.z);
  out += '\n';
}

// The body shared by OFF and ASCII PLY: one "x y z" line per point, then one
// "k i_1 ... i_k" line per face (0-based indices). Flushes everything.
inline void writePointAndCountedFaceLines(std::ostream& out, std::string& chunk, const PolygonMesh& mesh) {
  for (const Vec3& p : mesh.points) {
    appendPoint(chunk, p);
    flushChunk(out, chunk);
  }
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    appendUnsigned(chunk, mesh.faceSize(f));
    for (std::uint32_t k = mesh.faceOffsets[f]; k < mesh.faceOffsets[f + 1]; ++k) {
      chunk += ' ';
      appendUnsigned(chunk, mesh.faceIndices[k]);
    }
    chunk += '\n';
    flushChunk(out, chunk);
  }
  flushChunk(out, chunk, true);
}

}  // namespace cagebake::detail
