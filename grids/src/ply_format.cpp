#include "ply_format.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "cagebake/grids/error.h"
#include "text_scan.h"

namespace cagebake::detail {

void writePly(std::ostream& out, const PolygonMesh& mesh) {
  std::size_t largestFace = 0;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) largestFace = std::max(largestFace, mesh.faceSize(f));
  std::string chunk = "ply\nformat ascii 1.0\ncomment written by cagebake\nelement vertex ";
  appendUnsigned(chunk, mesh.points.size());
  chunk += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  appendUnsigned(chunk, mesh.faceCount());
  chunk += largestFace > 255 ? "\nproperty list uint int vertex_indices\n" : "\nproperty list uchar int vertex_indices\n";
  chunk += "end_header\n";
  writePointAndCountedFaceLines(out, chunk, mesh);
}

}  // namespace cagebake::detail

namespace cagebake::detail {
namespace {

int plyTypeSize(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

struct PlyProperty {
  std::string name, type;
  bool list = false;
  std::string countType;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  bool fixedSize() const {
    for (const auto& p : properties)
      if (p.list || plyTypeSize(p.type) == 0) return false;
    return true;
  }
  std::uint64_t recordBytes() const {
    std::uint64_t b = 0;
    for (const auto& p : properties) b += p.list ? std::uint64_t(plyTypeSize(p.countType)) : std::uint64_t(plyTypeSize(p.type));
    return b;  // for lists: the count alone (a lower bound)
  }
};

}  // namespace

void checkPlyCounts(const std::string& path) {
  const std::string data = readWholeFile(path);
  const auto bad = [&](const std::string& message) { throw Error(ExitCode::DataError, path, message); };
  if (data.compare(0, 3, "ply") != 0) bad("not a PLY file (it does not start with 'ply')");
  const std::size_t end = data.find("end_header");
  if (end == std::string::npos) bad("PLY header has no 'end_header'");
  std::size_t bodyStart = data.find('\n', end);
  bodyStart = bodyStart == std::string::npos ? data.size() : bodyStart + 1;
  std::string format;
  std::vector<PlyElement> elements;
  LineReader lines(std::string_view(data).substr(0, end));
  std::string_view line;
  while (lines.next(line)) {
    Tokens t(line);
    std::string_view word, a, b, c;
    if (!t.next(word)) continue;
    if (word == "format") {
      t.next(a);
      format = std::string(a);
    } else if (word == "element") {
      std::int64_t count = -1;
      if (!t.next(a) || !t.next(b) || !parseInteger(b, count) || count < 0 || count > (std::int64_t(1) << 32))
        bad("PLY header line " + std::to_string(lines.lineNumber()) + " is not a valid 'element NAME COUNT'");
      elements.push_back({std::string(a), std::uint64_t(count), {}});
    } else if (word == "property") {
      if (elements.empty()) bad("PLY header: a property before any element");
      PlyProperty p;
      if (!t.next(a)) bad("PLY header line " + std::to_string(lines.lineNumber()) + ": property without a type");
      if (a == "list") {
        if (!t.next(a) || !t.next(b) || !t.next(c)) bad("PLY header line " + std::to_string(lines.lineNumber()) + ": bad list property");
        p = {std::string(c), std::string(b), true, std::string(a)};
      } else {
        if (!t.next(b)) bad("PLY header line " + std::to_string(lines.lineNumber()) + ": property without a name");
        p = {std::string(b), std::string(a), false, {}};
      }
      elements.back().properties.push_back(p);
    }
  }
  const PlyElement* vertex = nullptr;
  for (const auto& e : elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex || vertex->count == 0) bad("PLY file without vertices");
  int xyz[3] = {-1, -1, -1};
  for (std::size_t k = 0; k < vertex->properties.size(); ++k)
    for (int a = 0; a < 3; ++a)
      if (vertex->properties[k].name == std::string(1, char('x' + a)) && !vertex->properties[k].list) xyz[a] = int(k);
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) bad("PLY vertices without x, y and z properties");
  const std::string_view body = std::string_view(data).substr(bodyStart);

  if (format == "ascii") {
    LineReader rows(body);
    for (const PlyElement& e : elements) {
      for (std::uint64_t r = 0; r < e.count; ++r) {
        std::string_view row;
        do {
          if (!rows.next(row))
            bad("the header claims " + std::to_string(e.count) + " " + (e.name == "vertex" ? std::string("vertices") : e.name + "s") +
                " but the file holds " + std::to_string(r));
        } while (Tokens(row).atEnd());
        if (&e != vertex) continue;
        Tokens t(row);
        std::string_view token;
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          double v = 0;
          if (!t.next(token) || !parseDouble(token, v)) bad("vertex " + std::to_string(r) + " is not a row of numbers");
          // OpenMesh reads every coordinate as a float: one that overflows it is non-finite (and
          // derails OpenMesh's parse of the rest of the file).
          if ((int(k) == xyz[0] || int(k) == xyz[1] || int(k) == xyz[2]) && !isFiniteAsFloat(v))
            bad("vertex " + std::to_string(r) + " has a non-finite coordinate (" + std::string(token) +
                (std::isfinite(v) ? " overflows single precision)" : ")"));
        }
      }
    }
  } else if (format == "binary_little_endian" || format == "binary_big_endian") {
    std::uint64_t minimum = 0;
    for (const PlyElement& e : elements) minimum += e.count * e.recordBytes();
    if (minimum > body.size())
      bad("truncated: the header's element counts need at least " + std::to_string(minimum) + " bytes, the file has " +
          std::to_string(body.size()) + " after the header");
    if (format == "binary_little_endian" && &elements.front() == vertex && vertex->fixedSize()) {
      std::uint64_t offset[3] = {0, 0, 0}, at = 0;
      for (std::size_t k = 0; k < vertex->properties.size(); ++k) {
        for (int a = 0; a < 3; ++a)
          if (int(k) == xyz[a]) offset[a] = at;
        at += std::uint64_t(plyTypeSize(vertex->properties[k].type));
      }
      for (std::uint64_t r = 0; r < vertex->count; ++r)
        for (int a = 0; a < 3; ++a) {
          const std::string& type = vertex->properties[std::size_t(xyz[a])].type;
          const char* p = body.data() + r * at + offset[a];
          double v = 0;
          if (plyTypeSize(type) == 4 && (type == "float" || type == "float32")) {
            float f;
            std::memcpy(&f, p, 4);
            v = f;
          } else if (plyTypeSize(type) == 8) {
            std::memcpy(&v, p, 8);
          }
          if (!isFiniteAsFloat(v)) bad("vertex " + std::to_string(r) + " has a non-finite coordinate");
        }
    }
  } else {
    bad("unknown PLY format '" + format + "'");
  }
}

}  // namespace cagebake::detail
