#include "cagebake/grids/mesh.h"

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

std::vector<std::uint32_t> faceOfTriangles(const PolygonMesh& mesh) {
  std::vector<std::uint32_t> faceOf;
  for (std::uint32_t f = 0; f < mesh.faceCount(); ++f)
    for (std::size_t k = 2; k < mesh.faceSize(f); ++k) faceOf.push_back(f);
  return faceOf;
}

}  // namespace cagebake
