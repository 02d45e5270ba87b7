#include "self_intersection.h"

#include <algorithm>
#include <array>
#include <numeric>

namespace cagebake {
namespace {

double orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return dot(cross(b - a, c - a), d - a);
}

// Segment pq crossing triangle abc: its ends strictly on opposite sides of the plane, the
// crossing point in the closed triangle (on an edge or vertex counts: the surface is pierced
// there too, e.g. through the diagonal of a split quad).
bool segmentCrossesTriangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c, double tol) {
  const double sp = orient(a, b, c, p), sq = orient(a, b, c, q);
  if (!((sp > tol && sq < -tol) || (sp < -tol && sq > tol))) return false;
  const double t1 = orient(p, q, a, b), t2 = orient(p, q, b, c), t3 = orient(p, q, c, a);
  return (t1 >= -tol && t2 >= -tol && t3 >= -tol) || (t1 <= tol && t2 <= tol && t3 <= tol);
}

struct Box {
  Vec3 lo, hi;
};

}  // namespace

std::optional<std::pair<std::uint32_t, std::uint32_t>> findCrossingTriangles(const std::vector<Vec3>& points,
                                                                              const std::vector<Triangle>& triangles,
                                                                              double diagonal) {
  const double tol = 1e-12 * diagonal * diagonal * diagonal;
  const std::size_t n = triangles.size();
  std::vector<Box> box(n);
  for (std::size_t t = 0; t < n; ++t) {
    const Vec3 &a = points[triangles[t][0]], &b = points[triangles[t][1]], &c = points[triangles[t][2]];
    box[t].lo = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
    box[t].hi = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
  }
  // Sweep along x: only triangles whose x ranges overlap are compared.
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t i, std::uint32_t j) {
    return box[i].lo.x < box[j].lo.x || (box[i].lo.x == box[j].lo.x && i < j);
  });
  for (std::size_t oi = 0; oi < n; ++oi) {
    const std::uint32_t i = order[oi];
    const Triangle& ti = triangles[i];
    for (std::size_t oj = oi + 1; oj < n && box[order[oj]].lo.x <= box[i].hi.x; ++oj) {
      const std::uint32_t j = order[oj];
      if (box[j].lo.y > box[i].hi.y || box[i].lo.y > box[j].hi.y || box[j].lo.z > box[i].hi.z || box[i].lo.z > box[j].hi.z)
        continue;
      const Triangle& tj = triangles[j];
      int shared = 0, si = -1, sj = -1;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (ti[a] == tj[b]) {
            ++shared;
            si = a;
            sj = b;
          }
      if (shared >= 2) continue;
      const std::array<Vec3, 3> A = {points[ti[0]], points[ti[1]], points[ti[2]]};
      const std::array<Vec3, 3> B = {points[tj[0]], points[tj[1]], points[tj[2]]};
      bool crossing = false;
      if (shared == 1) {
        // Only the edges opposite the shared vertex can cross the other triangle's interior.
        crossing = segmentCrossesTriangle(A[(si + 1) % 3], A[(si + 2) % 3], B[0], B[1], B[2], tol) ||
                   segmentCrossesTriangle(B[(sj + 1) % 3], B[(sj + 2) % 3], A[0], A[1], A[2], tol);
      } else {
        for (int e = 0; e < 3 && !crossing; ++e)
          crossing = segmentCrossesTriangle(A[e], A[(e + 1) % 3], B[0], B[1], B[2], tol) ||
                     segmentCrossesTriangle(B[e], B[(e + 1) % 3], A[0], A[1], A[2], tol);
      }
      if (crossing) return std::make_pair(std::min(i, j), std::max(i, j));
    }
  }
  return std::nullopt;
}

}  // namespace cagebake
