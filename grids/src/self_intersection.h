// Crossing faces of a triangle mesh (the cage check "no self-intersection", docs/cages.md).
// Internal to cagebake_grids.
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

// The first pair (t1 < t2, in sweep order) of triangles that cross: an edge of one has its
// ends strictly on opposite sides of the other's plane (beyond 1e-12 x diagonal^3) and meets
// the closed other triangle. Pairs sharing an edge are the fold check's business; pairs
// sharing one vertex are tested with the edges opposite that vertex. Contacts where no edge
// leaves the other's plane on both sides (touching, coplanar overlap) are not reported
// (docs/cages.md).
std::optional<std::pair<std::uint32_t, std::uint32_t>> findCrossingTriangles(const std::vector<Vec3>& points,
                                                                              const std::vector<Triangle>& triangles,
                                                                              double diagonal);

}  // namespace cagebake
