// Small helpers shared by the text mesh formats (.obj, .off, .xyz): reading a whole file,
// walking its lines, splitting them into whitespace-separated tokens, parsing numbers
// strictly, quoting a line for an error message, and formatting doubles with 17
// significant digits, all independent of the process locale (number_text.h). Internal to cagebake_mesh_io.
#pragma once

#include <fcntl.h>
#include <fast_float/fast_float.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>
#include <string_view>

#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"
#include "cagebake/grids/mesh.h"
#include "cagebake/grids/number_text.h"

namespace cagebake::detail {

// The whole file's bytes, read-only; NoInput (66) when it cannot be opened or read (or is a
// directory). A regular file is mapped (mmap, MAP_POPULATE: the page cache's pages, no copy);
// anything else, or a file mmap refuses, is read with read() into a buffer. Copying through
// an istreambuf_iterator into a zero-filled string, as before, cost more than the parse on
// this machine's page faults (docs/formats.md "Reading speed"). A mapped file that another
// process truncates while it is read raises SIGBUS, as for any mmap reader; cagebake's own
// writes never truncate in place (they rename a finished temporary, atomic_file.h).
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    checkInputFile(path);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(ExitCode::NoInput, path, std::string("cannot open: ") + std::strerror(errno));
    struct Closer {
      int fd;
      ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        size_ = static_cast<std::size_t>(st.st_size);
        return;
      }
    }
    readAll(fd, path);
  }
  ~FileBytes() {
    if (map_) ::munmap(map_, size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  std::string_view view() const {
    return map_ ? std::string_view(static_cast<const char*>(map_), size_) : std::string_view(buffer_);
  }

 private:
  void readAll(int fd, const std::string& path) {
    std::size_t used = 0;
    while (true) {
      if (used == buffer_.size()) buffer_.resize(std::max<std::size_t>(2 * buffer_.size(), 1 << 16));
      const ssize_t n = ::read(fd, &buffer_[used], buffer_.size() - used);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw Error(ExitCode::NoInput, path, std::string("read error: ") + std::strerror(errno));
      if (n == 0) break;
      used += static_cast<std::size_t>(n);
    }
    buffer_.resize(used);
  }

  void* map_ = nullptr;
  std::size_t size_ = 0;
  std::string buffer_;
};

// Asks for transparent huge pages over a freshly reserved array (`bytes` of capacity at `p`):
// filling a 100 MB array page by page costs ~25k page faults, a real share of a parse on a VM.
// Only the 2 MiB-aligned interior is advised; a no-op where THP is off or for small arrays.
inline void adviseHugePages(const void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (p && end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Reserves `n` elements of `v` and advises huge pages for them.
template <class Vector>
void reserveLarge(Vector& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(typename Vector::value_type));
}

// The whole file as a string (for callers that keep it).
inline std::string readWholeFile(const std::string& path) { return std::string(FileBytes(path).view()); }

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

// Whitespace-separated tokens of one line. With `hashEndsLine`, a '#' ends the line (the
// tokens of withoutComment(line), without a second pass over it).
class Tokens {
 public:
  explicit Tokens(std::string_view line, bool hashEndsLine = false) : line_(line), hash_(hashEndsLine) {}
  bool next(std::string_view& token) {
    if (!skipBlanks()) return false;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !isBlank(line_[pos_]) && !(hash_ && line_[pos_] == '#')) ++pos_;
    token = line_.substr(start, pos_ - start);
    return true;
  }
  bool atEnd() { return !skipBlanks(); }

 private:
  // Skips blanks; false at the end of the line (or at a '#' with hash_, which then ends it).
  bool skipBlanks() {
    while (pos_ < line_.size() && isBlank(line_[pos_])) ++pos_;
    if (hash_ && pos_ < line_.size() && line_[pos_] == '#') line_ = line_.substr(0, pos_);
    return pos_ < line_.size();
  }

  std::string_view line_;
  bool hash_;
  std::size_t pos_ = 0;
};

// A double from the whole token, in strtod's C-locale syntax whatever the process locale
// (number_text.h: decimal, exponent, hexadecimal, "nan", "inf", "infinity"). Out-of-range
// values come back as +-inf or as the underflowed value, as strtod returns them, so that
// overflow is reported as a non-finite coordinate rather than as unparsable. False when the
// token is not entirely a number.
// The common case (decimal digits) inline; anything fast_float does not take whole goes to
// cagebake::parseDouble, which has the same fast path and then strtod_l's C syntax.
inline bool parseDouble(std::string_view token, double& value) {
  const char* last = token.data() + token.size();
  const fast_float::from_chars_result r = fast_float::from_chars(token.data(), last, value);
  if (r.ec == std::errc() && r.ptr == last && !token.empty()) return true;
  return cagebake::parseDouble(token, value);
}

// True when `v` is finite once rounded to float (PLY and STL coordinates are single precision):
// 1e39 parses as a finite double but overflows a float.
inline bool isFiniteAsFloat(double v) { return std::fabs(v) <= double(std::numeric_limits<float>::max()); }

// A decimal integer (optional sign) from the whole token (std::from_chars: no locale);
// magnitudes above 2^62 are refused as unparsable (no file can hold that many vertices).
inline bool parseInteger(std::string_view token, std::int64_t& value) {
  const char* p = token.data();
  const char* const end = p + token.size();
  bool negative = false;
  if (p < end && (*p == '+' || *p == '-')) negative = *p++ == '-';
  std::uint64_t v = 0;
  const std::from_chars_result r = std::from_chars(p, end, v);  // unsigned: no second sign
  if (p == end || r.ec != std::errc() || r.ptr != end || v > (std::uint64_t(1) << 62)) return false;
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

// Appends `v` with 17 significant digits (%.17g in the C locale: every double round-trips
// exactly), whatever the process locale.
inline void appendDouble(std::string& out, double v) { cagebake::appendDouble(out, v, 17); }

inline void appendUnsigned(std::string& out, std::uint64_t v) { cagebake::appendUnsigned(out, v); }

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
