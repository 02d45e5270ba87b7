// Mesh containers: polygon meshes as read from disk, and the triangulated form every
// algorithm works on.
//
// PolygonMesh keeps the file's faces verbatim (so a deformed model is written back with
// its own polygons). TriangleMesh is what cages become after deterministic triangulation:
// polygon (p0, p1, ..., pk) becomes the fan (p0, p1, p2), (p0, p2, p3), ..., (p0, pk-1, pk).
// For a quad (a, b, c, d) that is the diagonal a-c. Orientation is preserved.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/vec3.h"

namespace cagebake {

using Triangle = std::array<std::uint32_t, 3>;

struct PolygonMesh {
  std::vector<Vec3> points;                  // #P positions
  std::vector<std::uint32_t> faceOffsets{0};  // #F + 1 offsets into faceIndices
  std::vector<std::uint32_t> faceIndices;     // vertex indices of all faces, concatenated

  std::size_t faceCount() const { return faceOffsets.size() - 1; }
  std::size_t faceSize(std::size_t f) const { return faceOffsets[f + 1] - faceOffsets[f]; }
  bool hasPolygons() const;  // any face with more than 3 vertices
};

struct TriangleMesh {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};

// Fan triangulation as documented above. Faces must have >= 3 vertices and valid
// indices; use validateCage / the loaders, which check that, before calling.
TriangleMesh triangulate(const PolygonMesh& mesh);

// Bounding box of the points that triangles reference (unreferenced points are ignored, as
// for a cage's diagonal). Empty triangles: lo = +inf, hi = -inf.
struct Bounds {
  Vec3 lo, hi;
  double diagonal() const;
};
Bounds referencedBounds(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

// Unit normal of the triangle (a, b, c), counter-clockwise: normalize((b - a) x (c - a)).
inline Vec3 triangleNormal(const Vec3& a, const Vec3& b, const Vec3& c) { return normalized(cross(b - a, c - a)); }

// For each triangle triangulate() makes, the index of the file face it came from.
std::vector<std::uint32_t> faceOfTriangles(const PolygonMesh& mesh);

}  // namespace cagebake
