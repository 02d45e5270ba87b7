// Cages for property tests (methods.md section 4): tetrahedron, cube, octahedron, an L prism,
// a U prism with two limbs close together, a comb with a thin tooth, an icosphere with
// 162 vertices; plus random interior/exterior points and a rigid-motion helper.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake::testing {

struct NamedCage {
  std::string name;
  Cage cage;
  bool convex;
};

TriangleMesh tetrahedronMesh();
TriangleMesh cubeMesh();        // [0,1]^3, 12 triangles
TriangleMesh octahedronMesh();
TriangleMesh lPrismMesh();
TriangleMesh uPrismMesh();      // limbs 0.05 apart
TriangleMesh thinCombMesh();    // a tooth 0.004 wide
TriangleMesh icosphereMesh(int subdivisions);  // 2 -> 162 vertices
TriangleMesh blobMesh(unsigned seed);          // icosphere(2) with radii in [0.65, 1.35]: non-convex

// Extrudes a simple counter-clockwise polygon in the xy plane from z = 0 to z = height.
TriangleMesh extrudePolygon(const std::vector<std::array<double, 2>>& polygon, double height);

// Applies x -> scale * R x + t to every vertex (R from three angles).
TriangleMesh transformed(TriangleMesh mesh, double scale, const Vec3& angles, const Vec3& translation);
Vec3 applyTransform(const Vec3& x, double scale, const Vec3& angles, const Vec3& translation);

// Every test cage, each also in a rotated, scaled, translated copy.
const std::vector<NamedCage>& allCages();

// Winding number of the cage around x (sum of signed solid angles / 4 pi), independent of
// the product's code paths.
double windingNumber(const Cage& cage, const Vec3& x);
double distanceToSurface(const Cage& cage, const Vec3& x);

// Uniform points in the bounding box (grown by `grow` * diagonal) with winding number
// `inside` (true: ~1) and at least `minDistance` * diagonal from the surface.
std::vector<Vec3> samplePoints(const Cage& cage, std::size_t count, bool inside, double minDistance,
                               unsigned seed, double grow = 0.3);

}  // namespace cagebake::testing
