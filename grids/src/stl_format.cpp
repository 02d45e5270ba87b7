#include "stl_format.h"

#include <cmath>
#include <cstdint>
#include <map>
#include <cctype>
#include <cstring>
#include <limits>

#include "cagebake/grids/error.h"
#include "text_scan.h"

namespace cagebake::detail {
namespace {

void appendFloats(std::string& out, const Vec3& v) {
  const float f[3] = {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
  char bytes[sizeof f];
  std::memcpy(bytes, f, sizeof f);  // little-endian hosts only, as the weights file
  out.append(bytes, sizeof bytes);
}

}  // namespace

void writeStl(std::ostream& out, const PolygonMesh& mesh, const std::string& path) {
  const TriangleMesh triangles = triangulate(mesh);
  if (triangles.triangles.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(ExitCode::CannotCreate, path, "too many triangles for STL (at most 2^32 - 1)");
  std::string chunk(80, ' ');
  const char title[] = "binary STL written by cagebake";
  std::memcpy(&chunk[0], title, sizeof title - 1);
  const std::uint32_t count = static_cast<std::uint32_t>(triangles.triangles.size());
  char countBytes[4];
  std::memcpy(countBytes, &count, 4);
  chunk.append(countBytes, 4);
  for (const Triangle& t : triangles.triangles) {
    const Vec3 &a = mesh.points[t[0]], &b = mesh.points[t[1]], &c = mesh.points[t[2]];
    appendFloats(chunk, triangleNormal(a, b, c));
    appendFloats(chunk, a);
    appendFloats(chunk, b);
    appendFloats(chunk, c);
    chunk.append(2, '\0');
    flushChunk(out, chunk);
  }
  flushChunk(out, chunk, true);
}

}  // namespace cagebake::detail

namespace cagebake::detail {
namespace {

struct CornerKey {
  float x, y, z;
  bool operator<(const CornerKey& o) const {
    return std::memcmp(this, &o, sizeof(CornerKey)) < 0;  // bitwise: -0 and 0 stay distinct, as stored
  }
};

class StlBuilder {
 public:
  explicit StlBuilder(const std::string& path) : path_(path) {}
  void corner(double x, double y, double z, std::size_t triangle) {
    if (!isFiniteAsFloat(x) || !isFiniteAsFloat(y) || !isFiniteAsFloat(z))  // 1e39 overflows the float
      throw Error(ExitCode::DataError, path_, "triangle " + std::to_string(triangle) + " has a non-finite coordinate");
    const CornerKey key{float(x), float(y), float(z)};
    auto it = index_.find(key);
    if (it == index_.end()) {
      it = index_.emplace(key, std::uint32_t(mesh_.points.size())).first;
      mesh_.points.push_back({double(key.x), double(key.y), double(key.z)});
    }
    mesh_.faceIndices.push_back(it->second);
    if (mesh_.faceIndices.size() % 3 == 0) mesh_.faceOffsets.push_back(std::uint32_t(mesh_.faceIndices.size()));
  }
  PolygonMesh finish() {
    if (mesh_.faceCount() == 0) throw Error(ExitCode::DataError, path_, "no triangles: not a mesh");
    return std::move(mesh_);
  }

 private:
  const std::string& path_;
  PolygonMesh mesh_;
  std::map<CornerKey, std::uint32_t> index_;
};

// Whitespace-separated words of a whole text (newlines included).
class Words {
 public:
  explicit Words(std::string_view text) : text_(text) {}
  bool next(std::string_view& word) {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (pos_ >= text_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    word = text_.substr(start, pos_ - start);
    return true;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
};

bool looksAscii(std::string_view data) {
  std::size_t i = 0;
  while (i < data.size() && isBlank(data[i])) ++i;
  if (data.substr(i, 5) != "solid") return false;
  return data.find("facet", i) != std::string_view::npos || data.find("endsolid", i) != std::string_view::npos;
}

PolygonMesh readAsciiStl(std::string_view data, const std::string& path) {
  StlBuilder builder(path);
  Words tokens(data);
  std::string_view t;
  const auto expect = [&](const char* word) {
    if (!tokens.next(t) || t != word)
      throw Error(ExitCode::DataError, path, std::string("ASCII STL: expected '") + word + "', found '" +
                                                 std::string(t.substr(0, 24)) + "'");
  };
  expect("solid");
  while (tokens.next(t) && t != "facet" && t != "endsolid") {}  // the solid's name
  std::size_t triangle = 0;
  while (t == "facet") {
    expect("normal");
    for (int k = 0; k < 3; ++k) tokens.next(t);
    expect("outer");
    expect("loop");
    for (int c = 0; c < 3; ++c) {
      expect("vertex");
      double v[3];
      for (double& x : v)
        if (!tokens.next(t) || !parseDouble(t, x))
          throw Error(ExitCode::DataError, path, "ASCII STL: triangle " + std::to_string(triangle) + " has a coordinate that is not a number");
      builder.corner(v[0], v[1], v[2], triangle);
    }
    expect("endloop");
    expect("endfacet");
    ++triangle;
    if (!tokens.next(t)) throw Error(ExitCode::DataError, path, "ASCII STL: truncated (no 'endsolid')");
  }
  if (t != "endsolid") throw Error(ExitCode::DataError, path, "ASCII STL: expected 'facet' or 'endsolid'");
  return builder.finish();
}

}  // namespace

PolygonMesh readStl(std::string_view data, const std::string& path) {
  if (data.empty()) throw Error(ExitCode::DataError, path, "empty file: not a mesh");
  if (looksAscii(data)) return readAsciiStl(data, path);
  if (data.size() < 84) throw Error(ExitCode::DataError, path, "binary STL: truncated (" + std::to_string(data.size()) + " bytes, the header alone is 84)");
  std::uint32_t count;
  std::memcpy(&count, data.data() + 80, 4);
  const std::uint64_t expected = 84 + 50ull * count;
  if (expected != data.size())
    throw Error(ExitCode::DataError, path,
                "binary STL: the header claims " + std::to_string(count) + " triangles (" + std::to_string(expected) +
                    " bytes) but the file has " + std::to_string(data.size()) + " bytes");
  StlBuilder builder(path);
  for (std::uint32_t t = 0; t < count; ++t) {
    const char* rec = data.data() + 84 + 50ull * t + 12;  // skip the stored normal
    for (int c = 0; c < 3; ++c) {
      float v[3];
      std::memcpy(v, rec + 12 * c, 12);
      builder.corner(v[0], v[1], v[2], t);
    }
  }
  return builder.finish();
}

}  // namespace cagebake::detail
