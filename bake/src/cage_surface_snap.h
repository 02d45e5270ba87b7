// Interpolation at the cage, shared by mean value (mean_value.cpp) and positive mean value
// coordinates (positive_mean_value.cpp): a point on a cage vertex gets that vertex's unit weight,
// a point on a triangle that triangle's barycentric coordinates. Private to cagebake_bake.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/triangle_geometry.h"

namespace cagebake::detail {

// True, and lambda[0 .. #V) set, when x lies within `tolerance` (world units) of a referenced
// cage vertex (checked first, in index order) or of a triangle (the first in index order whose
// plane and closest point are within it). distance[j] = |v_j - x|, height[t] = n_t . (v0(t) - x),
// referenced[j] = 0 for vertices no triangle uses (they never get weight). False leaves lambda
// untouched.
inline bool snapToCageSurface(const Cage& cage, const Vec3& x, const double* distance, const double* height,
                              const char* referenced, double tolerance, double* lambda) {
  const std::size_t nv = cage.vertexCount();
  for (std::size_t j = 0; j < nv; ++j)
    if (distance[j] <= tolerance && referenced[j]) {
      std::fill(lambda, lambda + nv, 0.0);
      lambda[j] = 1.0;
      return true;
    }
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    if (std::abs(height[t]) > tolerance) continue;
    const Triangle& tri = cage.triangles[t];
    Vec3 bary;
    const Vec3 c = closestPointOnTriangle(x, cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]], bary);
    if (norm(c - x) > tolerance) continue;
    std::fill(lambda, lambda + nv, 0.0);
    lambda[tri[0]] = bary.x;
    lambda[tri[1]] = bary.y;
    lambda[tri[2]] = bary.z;
    return true;
  }
  return false;
}

}  // namespace cagebake::detail
