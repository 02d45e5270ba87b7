// Does a posed cage, as read from a file, have the rest cage's topology?
//
// The rest cage is known by its triangles (a weights file and a bake store the cage after
// triangulation: mesh.h's fan from each polygon's first vertex). A posed cage has the same
// topology when its polygons, fan-triangulated from some vertex of each polygon, give exactly
// the rest cage's oriented triangles, each once, in any order: the polygons may be listed in
// another order and each may start at another of its vertices (a rotation, which keeps its
// orientation). Vertex indices must be the same: another vertex order, count or connectivity,
// or a reversed polygon, is another topology. Deformation then uses the rest triangles with
// the posed positions, so its result is bitwise what the rest cage's face order gives, for
// harmonic, mean value and Green coordinates alike (docs/cli.md "deform").
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cagebake/grids/mesh.h"

namespace cagebake {

// For each posed face (polygon), the rest triangles its fan matched, in fan order; empty
// when the topology differs (some polygon's fans from every starting vertex miss a rest
// triangle or reuse one, or rest triangles are left over). restVertexCount must equal
// posed.points.size() (callers check the count first and name it in their message).
// Runs in O(#corners * polygon size) with one hash table of the rest triangles. Never throws
// but std::bad_alloc.
std::vector<std::vector<std::uint32_t>> matchPosedFaces(const PolygonMesh& posed, std::size_t restVertexCount,
                                                        const std::vector<Triangle>& restTriangles);

// True when matchPosedFaces finds the topology equal.
bool samePosedTopology(const PolygonMesh& posed, std::size_t restVertexCount, const std::vector<Triangle>& restTriangles);

}  // namespace cagebake
