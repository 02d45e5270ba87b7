#include "cagebake/grids/triangle_geometry.h"

#include <cmath>

namespace cagebake {

Vec3 planeBarycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Signed areas of the sub-triangles (a, p, c) and (a, b, p) against the face normal. The
  // normal component of p - a cancels, so these are the projection's coordinates.
  const Vec3 n = cross(b - a, c - a);
  const double inv = 1.0 / dot(n, n);
  const double lb = dot(cross(p - a, c - a), n) * inv;
  const double lc = dot(cross(b - a, p - a), n) * inv;
  return {1.0 - lb - lc, lb, lc};
}

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary) {
  // Voronoi-region walk (vertex, edge, face regions), as in Ericson, Real-Time Collision
  // Detection, section 5.1.5.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) { bary = {1, 0, 0}; return a; }
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) { bary = {0, 1, 0}; return b; }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double t = d1 / (d1 - d3);
    bary = {1.0 - t, t, 0};
    return a + t * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) { bary = {0, 0, 1}; return c; }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double t = d2 / (d2 - d6);
    bary = {1.0 - t, 0, t};
    return a + t * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary = {0, 1.0 - t, t};
    return b + t * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  bary = {1.0 - v - w, v, w};
  return a + v * ab + w * ac;
}

double windingNumber(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles, const Vec3& x,
                     std::vector<std::array<double, 4>>& scratch) {
  scratch.resize(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const Vec3 a = vertices[v] - x;
    scratch[v] = {a.x, a.y, a.z, norm(a)};
  }
  double total = 0.0;
  for (const Triangle& t : triangles) {
    const auto& pa = scratch[t[0]];
    const auto& pb = scratch[t[1]];
    const auto& pc = scratch[t[2]];
    const Vec3 a{pa[0], pa[1], pa[2]}, b{pb[0], pb[1], pb[2]}, c{pc[0], pc[1], pc[2]};
    const double numerator = dot(a, cross(b, c));
    const double denominator = pa[3] * pb[3] * pc[3] + dot(a, b) * pc[3] + dot(a, c) * pb[3] + dot(b, c) * pa[3];
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * 3.14159265358979323846);
}

double windingNumber(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles, const Vec3& x) {
  std::vector<std::array<double, 4>> scratch;
  return windingNumber(vertices, triangles, x, scratch);
}

}  // namespace cagebake
