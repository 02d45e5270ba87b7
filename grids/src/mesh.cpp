#include "cagebake/grids/mesh.h"

#include <algorithm>
#include <cmath>

namespace cagebake {

bool PolygonMesh::hasPolygons() const {
  for (std::size_t f = 0; f < faceCount(); ++f)
    if (faceSize(f) > 3) return true;
  return false;
}

TriangleMesh triangulate(const PolygonMesh& mesh) {
  TriangleMesh out;
  out.points = mesh.points;
  out.triangles.reserve(mesh.faceIndices.size());
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    const std::uint32_t* v = mesh.faceIndices.data() + mesh.faceOffsets[f];
    for (std::size_t k = 1; k + 1 < mesh.faceSize(f); ++k) out.triangles.push_back({v[0], v[k], v[k + 1]});
  }
  return out;
}

double Bounds::diagonal() const { return norm(hi - lo); }

Bounds referencedBounds(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  Bounds b{{HUGE_VAL, HUGE_VAL, HUGE_VAL}, {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}};
  for (const Triangle& t : triangles)
    for (std::uint32_t v : t) {
      const Vec3& p = points[v];
      b.lo = {std::min(b.lo.x, p.x), std::min(b.lo.y, p.y), std::min(b.lo.z, p.z)};
      b.hi = {std::max(b.hi.x, p.x), std::max(b.hi.y, p.y), std::max(b.hi.z, p.z)};
    }
  return b;
}

std::vector<std::uint32_t> faceOfTriangles(const PolygonMesh& mesh) {
  std::vector<std::uint32_t> faceOf;
  for (std::uint32_t f = 0; f < mesh.faceCount(); ++f)
    for (std::size_t k = 2; k < mesh.faceSize(f); ++k) faceOf.push_back(f);
  return faceOf;
}

}  // namespace cagebake
