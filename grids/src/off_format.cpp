#include "off_format.h"

#include <cstdint>
#include <limits>
#include <string>

#include "cagebake/grids/error.h"
#include "text_scan.h"

namespace cagebake::detail {
namespace {

constexpr std::uint64_t kMaxIndex = std::numeric_limits<std::uint32_t>::max() - 1;

// Smallest lines that can parse: "0 0 0\n" for a vertex, "0\n" for a face (a valid face,
// "3 0 1 2\n", needs 8 bytes, but a shorter face line must still be reported as such).
constexpr std::uint64_t kMinVertexBytes = 6, kMinFaceBytes = 2;

struct Variant {
  const char* name;
  int minValues, maxValues;  // numbers on a vertex line
  const char* form;          // a vertex line, for messages
};
constexpr Variant kVariants[] = {{"OFF", 3, 3, "'x y z'"},
                                 {"COFF", 4, 7, "'x y z' and 1 to 4 colour values"},
                                 {"NOFF", 6, 6, "'x y z nx ny nz'"},
                                 {"CNOFF", 7, 10, "'x y z nx ny nz' and 1 to 4 colour values"}};

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The next line with content (comments removed), or false at the end.
bool nextContentLine(LineReader& lines, std::string_view& raw, std::string_view& content) {
  while (lines.next(raw)) {
    content = raw;  // tokenised with hashEndsLine: the '#' comment is dropped there
    if (!Tokens(content, true).atEnd()) return true;
  }
  return false;
}

Error lineError(const std::string& path, const LineReader& lines, std::string_view raw, const std::string& why) {
  return Error(ExitCode::DataError, path,
               "line " + std::to_string(lines.lineNumber()) + ": cannot parse " + quoteLine(raw) + " (" + why + ")");
}

}  // namespace

PolygonMesh readOff(std::string_view text, const std::string& path) {
  LineReader lines(text);
  std::string_view raw, content;
  if (!nextContentLine(lines, raw, content))
    throw Error(ExitCode::DataError, path, "not a readable .off mesh (no 'OFF' header)");

  // Header.
  Tokens header(content, true);
  std::string_view keyword;
  header.next(keyword);
  const Variant* variant = nullptr;
  for (const Variant& v : kVariants)
    if (keyword == v.name) variant = &v;
  if (variant == nullptr) {
    if (endsWith(keyword, "OFF"))
      throw Error(ExitCode::DataError, path, "unsupported OFF variant " + quoteLine(keyword),
                  "supported: OFF, COFF, NOFF, CNOFF (ASCII)");
    throw Error(ExitCode::DataError, path,
                "not a readable .off mesh (line " + std::to_string(lines.lineNumber()) + " is " + quoteLine(raw) +
                    ", not an 'OFF' header)");
  }

  // Counts, on the header line or on the next one.
  Tokens counts = header;
  if (counts.atEnd()) {
    if (!nextContentLine(lines, raw, content))
      throw Error(ExitCode::DataError, path, "truncated: the file ends before the 'nv nf ne' counts");
    counts = Tokens(content, true);
  } else {
    Tokens probe = header;
    std::string_view word;
    probe.next(word);
    if (word == "BINARY")
      throw Error(ExitCode::DataError, path, "binary OFF is not supported", "convert it to ASCII OFF, .obj or .ply");
  }
  std::int64_t value[3] = {0, 0, 0};
  {
    std::string_view token;
    int n = 0;
    while (counts.next(token)) {
      if (n == 3 || !parseInteger(token, value[n]) || value[n] < 0)
        throw lineError(path, lines, raw, "expected the counts 'nv nf ne'");
      ++n;
    }
    if (n != 3) throw lineError(path, lines, raw, "expected the counts 'nv nf ne'");
  }
  const std::uint64_t nv = static_cast<std::uint64_t>(value[0]), nf = static_cast<std::uint64_t>(value[1]);
  if (nv == 0) throw Error(ExitCode::DataError, path, "no vertices: not a mesh");

  // Refuse impossible counts before allocating anything for them.
  const std::uint64_t remaining = text.size() - lines.offset();
  if (nv > remaining || nf > remaining || nv * kMinVertexBytes + nf * kMinFaceBytes > remaining + 1)
    throw Error(ExitCode::DataError, path,
                "header claims " + std::to_string(nv) + (nv == 1 ? " vertex and " : " vertices and ") +
                    std::to_string(nf) + (nf == 1 ? " face" : " faces") + " but the file is only " +
                    std::to_string(text.size()) + " bytes");
  if (nv > kMaxIndex)
    throw Error(ExitCode::DataError, path, "too many vertices (at most " + std::to_string(kMaxIndex) + ")");

  PolygonMesh mesh;
  reserveLarge(mesh.points, nv);
  reserveLarge(mesh.faceOffsets, nf + 1);
  reserveLarge(mesh.faceIndices, 3 * nf);

  // Vertices.
  while (mesh.points.size() < nv) {
    if (!nextContentLine(lines, raw, content))
      throw Error(ExitCode::DataError, path,
                  "truncated: header claims " + std::to_string(nv) + " vertices but the file ends after " +
                      std::to_string(mesh.points.size()));
    Tokens tokens(content, true);
    std::string_view token;
    double v[10];
    int n = 0;
    bool ok = true;
    while (ok && tokens.next(token)) ok = n < variant->maxValues && parseDouble(token, v[n++]);
    if (!ok || n < variant->minValues)
      throw lineError(path, lines, raw,
                      "expected vertex " + std::to_string(mesh.points.size()) + " as " + variant->form);
    mesh.points.push_back({v[0], v[1], v[2]});
  }

  // Faces.
  while (mesh.faceCount() < nf) {
    const std::size_t face = mesh.faceCount();
    if (!nextContentLine(lines, raw, content))
      throw Error(ExitCode::DataError, path,
                  "truncated: header claims " + std::to_string(nf) + " faces but the file ends after " +
                      std::to_string(face));
    Tokens tokens(content, true);
    std::string_view token;
    std::int64_t k = 0;
    // The message is built only when needed: no allocation per face.
    const auto expected = [face] { return "expected face " + std::to_string(face) + " as 'k i1 .. ik'"; };
    if (!tokens.next(token) || !parseInteger(token, k) || k < 0) throw lineError(path, lines, raw, expected());
    if (k < 3) throw Error(ExitCode::DataError, path, "face " + std::to_string(face) + " has fewer than 3 vertices");
    for (std::int64_t i = 0; i < k; ++i) {
      std::int64_t index = 0;
      if (!tokens.next(token) || !parseInteger(token, index)) throw lineError(path, lines, raw, expected());
      if (index < 0 || static_cast<std::uint64_t>(index) >= nv)
        throw Error(ExitCode::DataError, path,
                    "face " + std::to_string(face) + " references vertex " + std::to_string(index) +
                        " but there are only " + std::to_string(nv) + " vertices");
      mesh.faceIndices.push_back(static_cast<std::uint32_t>(index));
    }
    int colours = 0;
    double ignored = 0;
    while (tokens.next(token))
      if (++colours > 4 || !parseDouble(token, ignored)) throw lineError(path, lines, raw, expected() + ", then a colour");
    if (mesh.faceIndices.size() >= kMaxIndex)
      throw Error(ExitCode::DataError, path, "too many face indices (at most " + std::to_string(kMaxIndex) + ")");
    mesh.faceOffsets.push_back(static_cast<std::uint32_t>(mesh.faceIndices.size()));
  }

  if (nextContentLine(lines, raw, content)) throw lineError(path, lines, raw, "nothing may follow the last face");
  return mesh;
}

void writeOff(std::ostream& out, const PolygonMesh& mesh) {
  std::string chunk = "OFF\n";
  appendUnsigned(chunk, mesh.points.size());
  chunk += ' ';
  appendUnsigned(chunk, mesh.faceCount());
  chunk += " 0\n";
  writePointAndCountedFaceLines(out, chunk, mesh);
}

}  // namespace cagebake::detail
