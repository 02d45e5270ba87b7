#include "stl_format.h"

#include <cstdint>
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
