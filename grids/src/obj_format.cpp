#include "obj_format.h"

#include <cstdint>
#include <limits>
#include <string>

#include "cagebake/grids/error.h"
#include "text_scan.h"

namespace cagebake::detail {
namespace {

constexpr std::uint64_t kMaxIndex = std::numeric_limits<std::uint32_t>::max() - 1;

// Statements that carry nothing cagebake uses: texture and normal data, grouping, materials,
// display attributes, and line and point elements.
bool isIgnoredKeyword(std::string_view k) {
  static const char* const ignored[] = {"vt", "vn", "vp", "o", "g", "s", "mg", "usemtl", "mtllib", "usemap", "maplib",
                                         "l", "p", "lod", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj",
                                         "ctech", "stech"};
  for (const char* name : ignored)
    if (k == name) return true;
  return false;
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

// One face corner: 'i', 'i/t', 'i//n' or 'i/t/n'; returns the vertex index as written.
bool parseCorner(std::string_view token, std::int64_t& index) {
  const std::size_t slash1 = token.find('/');
  if (!parseInteger(token.substr(0, slash1), index)) return false;
  if (slash1 == std::string_view::npos) return true;
  std::int64_t ignored = 0;
  const std::string_view rest = token.substr(slash1 + 1);
  const std::size_t slash2 = rest.find('/');
  if (slash2 == std::string_view::npos) return parseInteger(rest, ignored);                  // i/t
  const std::string_view texture = rest.substr(0, slash2), normal = rest.substr(slash2 + 1);
  if (!texture.empty() && !parseInteger(texture, ignored)) return false;                     // i/t/n
  return parseInteger(normal, ignored);                                                       // i//n
}

struct FaceProblem {
  std::size_t face = SIZE_MAX;  // SIZE_MAX: none
  bool tooShort = false;
  std::int64_t vertex = 0;      // 0-based, for an index out of range
};

}  // namespace

PolygonMesh readObj(std::string_view text, const std::string& path) {
  PolygonMesh mesh;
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
    Tokens tokens(withoutComment(line));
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
      ok = false;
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
  if (mesh.points.empty()) throw Error(ExitCode::DataError, path, "no vertices: not a mesh");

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
  return mesh;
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
