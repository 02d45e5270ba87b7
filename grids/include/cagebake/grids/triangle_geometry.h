// Small exact-as-possible helpers on single triangles, in world space.
#pragma once

#include <array>
#include <vector>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

// Barycentric coordinates of the orthogonal projection of p onto the plane of (a, b, c).
// Coordinates may be negative (projection outside the triangle); they sum to 1 and
// satisfy l0*a + l1*b + l2*c = projection. The triangle must not be degenerate.
Vec3 planeBarycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Closest point on the closed triangle (a, b, c) to p, with its barycentric coordinates
// (all >= 0, summing to 1) written to `bary`.
Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary);

// Winding number of a closed, outward-oriented triangle mesh around x: the sum of the signed
// solid angles of its triangles (Van Oosterom & Strackee) over 4 pi; 1 inside, 0 outside,
// 1/2 on the surface. `scratch` (resized to #vertices) holds v - x and |v - x| per vertex, so
// repeated calls allocate nothing.
double windingNumber(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles, const Vec3& x,
                     std::vector<std::array<double, 4>>& scratch);
double windingNumber(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles, const Vec3& x);

}  // namespace cagebake
