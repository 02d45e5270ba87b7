#include "obj_format.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "cagebake/grids/error.h"
#include "text_scan.h"

namespace cagebake::detail {
namespace {

constexpr std::uint64_t kMaxIndex = std::numeric_limits<std::uint32_t>::max() - 1;

// Statements skipped silently: texture and normal data, grouping, materials, display
// attributes, and line and point elements. They carry nothing cagebake uses and lose nothing
// it could.
bool isIgnoredKeyword(std::string_view k) {
  static const char* const ignored[] = {"vt", "vn", "o", "g", "s", "mg", "usemtl", "mtllib", "usemap", "maplib",
                                         "l", "p", "lod", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj",
                                         "ctech", "stech"};
  for (const char* name : ignored)
    if (k == name) return true;
  return false;
}

// A keyword as OBJ spells them: a letter, then letters, digits or '_'.
bool isKeywordLike(std::string_view k) {
  if (k.empty() || !std::isalpha(static_cast<unsigned char>(k[0]))) return false;
  for (char c : k)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

// True when every byte of `line` is printable ASCII, a tab or part of a well-formed UTF-8
// sequence: a statement of text, not binary data (which stays an error).
bool isTextLine(std::string_view line) {
  for (std::size_t i = 0; i < line.size();) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t') || c == 0x7f) return false;
      ++i;
      continue;
    }
    const std::size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (n == 0 || i + n > line.size()) return false;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(line[i + k]) & 0xc0) != 0x80) return false;
    i += n;
  }
  return true;
}

// True when every token of the statement is a number: a stray line of numbers, such as an
// OFF-style count line "28388 56772 0" some exporters write after the first comment.
bool isNumberLine(std::string_view keyword, Tokens tokens) {
  double ignored = 0;
  if (!parseDouble(keyword, ignored)) return false;
  std::string_view token;
  while (tokens.next(token))
    if (!parseDouble(token, ignored)) return false;
  return true;
}

// A statement cagebake does not use and may skip with a warning: an unknown keyword
// (free-form geometry: vp cstype deg bmat step curv curv2 surf parm trim hole scrv sp end
// con; or any other) on a line of text, or a line of numbers.
bool isSkippable(std::string_view keyword, const Tokens& rest, std::string_view line) {
  return isTextLine(line) && (isKeywordLike(keyword) || isNumberLine(keyword, rest));
}

// 'x y z', 'x y z w' or 'x y z r g b' after the 'v'.
bool parseVertex(Tokens& tokens, Vec3& p) {
  double values[7];
  int n = 0;
  std::string_view token;
  while (tokens.next(token)) {
    if (n == 7 || !parseDouble(token, values[n])) return false;
    ++n;
  }
  if (n != 3 && n != 4 && n != 6 && n != 7) return false;
  p = {values[0], values[1], values[2]};
  return true;
}

// A decimal integer (optional sign) at the start of `s`; advances past it. The token
// grammar of parseInteger, without a second scan for the '/'.
bool parseLeadingInteger(const char*& p, const char* end, std::int64_t& value) {
  const char* q = p;
  while (q < end && *q != '/') ++q;
  if (!parseInteger(std::string_view(p, std::size_t(q - p)), value)) return false;
  p = q;
  return true;
}

// One face corner: 'i', 'i/t', 'i//n' or 'i/t/n'; returns the vertex index as written.
bool parseCorner(std::string_view token, std::int64_t& index) {
  const char* p = token.data();
  const char* const end = p + token.size();
  if (!parseLeadingInteger(p, end, index)) return false;
  if (p == end) return true;  // i
  ++p;                        // the first '/'
  std::int64_t ignored = 0;
  if (p < end && *p == '/') return ++p, parseLeadingInteger(p, end, ignored) && p == end;  // i//n
  if (!parseLeadingInteger(p, end, ignored)) return false;                                  // i/t...
  if (p == end) return true;                                                                // i/t
  ++p;
  return parseLeadingInteger(p, end, ignored) && p == end;                                  // i/t/n
}

// Reserves for as many vertices and faces as the text has lines (std::count: a vectorised
// pass), so that the arrays are allocated once, not grown by copying. Capacity never
// touched stays virtual memory: no page is faulted in for it.
void reserveFor(std::string_view text, PolygonMesh& mesh) {
  const std::size_t lines = std::size_t(std::count(text.begin(), text.end(), '\n')) + 1;
  reserveLarge(mesh.points, lines);
  reserveLarge(mesh.faceOffsets, lines + 1);
  reserveLarge(mesh.faceIndices, 3 * lines);
}

struct FaceProblem {
  std::size_t face = SIZE_MAX;  // SIZE_MAX: none
  bool tooShort = false;
  std::int64_t vertex = 0;      // 0-based, for an index out of range
};

}  // namespace

PolygonMesh readObj(std::string_view text, const std::string& path, ObjSkipped* skippedOut) {
  PolygonMesh mesh;
  reserveFor(text, mesh);
  ObjSkipped skipped;
  LineReader lines(text);
  std::string_view raw;
  std::string joined;  // a line with '\' continuations
  std::size_t badLine = 0;
  std::string badText;
  FaceProblem problem;

  while (lines.next(raw)) {
    const std::size_t lineNumber = lines.lineNumber();
    std::string_view line = raw;
    // A '\' at the very end of a line (outside a comment) continues it on the next line.
    if (!line.empty() && line.back() == '\\' && line.find('#') == std::string_view::npos) {
      joined.assign(line.substr(0, line.size() - 1));
      std::string_view more;
      while (lines.next(more)) {
        const bool continues = !more.empty() && more.back() == '\\' && more.find('#') == std::string_view::npos;
        joined += ' ';
        joined.append(continues ? more.substr(0, more.size() - 1) : more);
        if (!continues) break;
      }
      line = joined;
    }
    Tokens tokens(line, true);  // '#' starts a comment
    std::string_view keyword;
    if (!tokens.next(keyword)) continue;  // blank or comment

    bool ok = true;
    if (keyword == "v") {
      Vec3 p;
      ok = parseVertex(tokens, p);
      if (ok) {
        if (mesh.points.size() >= kMaxIndex)
          throw Error(ExitCode::DataError, path, "too many vertices (at most " + std::to_string(kMaxIndex) + ")");
        mesh.points.push_back(p);
        if (badLine != 0) break;  // enough to know the file has vertices
      }
    } else if (badLine != 0) {
      continue;  // after the first bad line only look for a vertex
    } else if (keyword == "f") {
      const std::size_t face = mesh.faceCount();
      const std::size_t first = mesh.faceIndices.size();
      std::string_view token;
      while (ok && tokens.next(token)) {
        std::int64_t index = 0;
        ok = parseCorner(token, index);
        if (!ok) break;
        // 1-based; negative: relative to the vertices defined so far; 0 is no vertex.
        const std::int64_t vertex = index > 0 ? index - 1
                                    : index < 0 ? static_cast<std::int64_t>(mesh.points.size()) + index
                                                : -1;
        if ((vertex < 0 || static_cast<std::uint64_t>(vertex) >= kMaxIndex) && problem.face == SIZE_MAX) {
          problem.face = face;
          problem.vertex = vertex;
        }
        mesh.faceIndices.push_back(vertex < 0 || static_cast<std::uint64_t>(vertex) >= kMaxIndex
                                       ? 0u
                                       : static_cast<std::uint32_t>(vertex));
      }
      if (ok) {
        if (mesh.faceIndices.size() >= kMaxIndex)
          throw Error(ExitCode::DataError, path, "too many face indices (at most " + std::to_string(kMaxIndex) + ")");
        if (mesh.faceIndices.size() - first < 3 && problem.face == SIZE_MAX) {
          problem.face = face;
          problem.tooShort = true;
        }
        mesh.faceOffsets.push_back(static_cast<std::uint32_t>(mesh.faceIndices.size()));
      } else {
        mesh.faceIndices.resize(first);
      }
    } else if (!isIgnoredKeyword(keyword)) {
      ok = isSkippable(keyword, tokens, withoutComment(line));
      if (ok && skipped.count++ == 0) {
        skipped.firstLine = lineNumber;
        skipped.firstText = quoteLine(line);
      }
    }
    if (!ok && badLine == 0) {
      badLine = lineNumber;
      badText = quoteLine(line);
      if (!mesh.points.empty()) break;
    }
  }

  if (badLine != 0) {
    const std::string what = "line " + std::to_string(badLine) + ": cannot parse " + badText;
    if (mesh.points.empty()) throw Error(ExitCode::DataError, path, "no vertices: not a mesh (" + what + ")");
    throw Error(ExitCode::DataError, path, what);
  }
  if (mesh.points.empty())
    throw Error(ExitCode::DataError, path,
                skipped.count == 0 ? std::string("no vertices: not a mesh")
                                   : "no vertices: not a mesh (" + describeSkipped(skipped) + ")");

  // Positive indices may point forward; check them now that every vertex is known. The
  // first face with a problem, in file order, is reported.
  const std::size_t n = mesh.points.size();
  const std::size_t before = problem.face == SIZE_MAX ? mesh.faceCount() : problem.face;
  bool found = false;
  for (std::size_t f = 0; f < before && !found; ++f)
    for (std::uint32_t k = mesh.faceOffsets[f]; k < mesh.faceOffsets[f + 1] && !found; ++k)
      if (mesh.faceIndices[k] >= n) {
        problem = {f, false, static_cast<std::int64_t>(mesh.faceIndices[k])};
        found = true;
      }
  if (problem.face != SIZE_MAX) {
    if (problem.tooShort)
      throw Error(ExitCode::DataError, path, "face " + std::to_string(problem.face) + " has fewer than 3 vertices");
    throw Error(ExitCode::DataError, path,
                "face " + std::to_string(problem.face) + " references vertex " + std::to_string(problem.vertex) +
                    " but there are only " + std::to_string(n) + " vertices");
  }
  if (skippedOut) *skippedOut = std::move(skipped);
  return mesh;
}

std::string describeSkipped(const ObjSkipped& s) {
  return "skipped " + std::to_string(s.count) + (s.count == 1 ? " statement" : " statements") +
         " cagebake does not use (" + (s.count == 1 ? "line " : "the first on line ") + std::to_string(s.firstLine) +
         ": " + s.firstText + ")";
}

void writeObj(std::ostream& out, const PolygonMesh& mesh) {
  std::string chunk = "# written by cagebake\n";
  for (const Vec3& p : mesh.points) {
    chunk += "v ";
    appendPoint(chunk, p);
    flushChunk(out, chunk);
  }
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    chunk += 'f';
    for (std::uint32_t k = mesh.faceOffsets[f]; k < mesh.faceOffsets[f + 1]; ++k) {
      chunk += ' ';
      appendUnsigned(chunk, std::uint64_t(mesh.faceIndices[k]) + 1);
    }
    chunk += '\n';
    flushChunk(out, chunk);
  }
  flushChunk(out, chunk, true);
}

}  // namespace cagebake::detail
