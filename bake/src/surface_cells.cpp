// Corners of the trilinear cells the cage surface touches (surface_cells.h).
#include "cagebake/bake/surface_cells.h"

#include <algorithm>
#include <cmath>

namespace cagebake {
namespace {

// Separated along `axis` when the triangle's projection misses the box's, [-r, r].
bool separatedAlong(const Vec3& axis, const Vec3& a, const Vec3& b, const Vec3& c, double half) {
  const double pa = dot(axis, a), pb = dot(axis, b), pc = dot(axis, c);
  const double r = half * (std::fabs(axis.x) + std::fabs(axis.y) + std::fabs(axis.z));
  return std::min({pa, pb, pc}) > r || std::max({pa, pb, pc}) < -r;
}

}  // namespace

bool triangleTouchesBox(const Vec3& a, const Vec3& b, const Vec3& c, double half) {
  for (int k = 0; k < 3; ++k)
    if (std::min({a[k], b[k], c[k]}) > half || std::max({a[k], b[k], c[k]}) < -half) return false;
  const Vec3 edges[3] = {b - a, c - b, a - c};
  if (separatedAlong(cross(edges[0], edges[1]), a, b, c, half)) return false;
  const Vec3 units[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const Vec3& e : edges)
    for (const Vec3& u : units)
      if (separatedAlong(cross(u, e), a, b, c, half)) return false;
  return true;
}

namespace {

// Calls corner(s) for the 8 corners of every cell a triangle touches (repeats included).
template <class Corner>
void forEachSurfaceCellCorner(const Cage& cage, const BakeDomain& domain, Corner&& corner) {
  const std::int64_t dims[3] = {domain.dims[0], domain.dims[1], domain.dims[2]};
  if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2) return;  // no cells (never for a real domain)
  // A hair over half a voxel: a triangle exactly on a cell face touches both cells.
  constexpr double kHalf = 0.5 + 1e-9;
  for (const Triangle& t : cage.triangles) {
    const Vec3 p[3] = {domain.toIndex(cage.vertices[t[0]]), domain.toIndex(cage.vertices[t[1]]),
                       domain.toIndex(cage.vertices[t[2]])};
    std::int64_t lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::clamp<std::int64_t>(std::int64_t(std::floor(std::min({p[0][k], p[1][k], p[2][k]}) - 1e-7)), 0, dims[k] - 2);
      hi[k] = std::clamp<std::int64_t>(std::int64_t(std::floor(std::max({p[0][k], p[1][k], p[2][k]}) + 1e-7)), 0, dims[k] - 2);
    }
    // Walk the columns along the normal's dominant axis a: in each, only the cells the plane
    // n.x = d crosses over the column's square can touch the triangle.
    const Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
    const int a = std::fabs(n.x) >= std::fabs(n.y) && std::fabs(n.x) >= std::fabs(n.z) ? 0 : (std::fabs(n.y) >= std::fabs(n.z) ? 1 : 2);
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const double d = dot(n, p[0]);
    // Rounding puts p[1], p[2] slightly off the plane n.x = d (more for slivers): widen by it.
    const double slack = n[a] != 0.0 ? std::max(std::fabs(dot(n, p[1]) - d), std::fabs(dot(n, p[2]) - d)) / std::fabs(n[a]) + 1e-7 : 0.0;
    std::int64_t cell[3];
    for (cell[b] = lo[b]; cell[b] <= hi[b]; ++cell[b])
      for (cell[c] = lo[c]; cell[c] <= hi[c]; ++cell[c]) {
        std::int64_t from = lo[a], to = hi[a];
        if (n[a] != 0.0) {
          double tmin = HUGE_VAL, tmax = -HUGE_VAL;
          for (int corner = 0; corner < 4; ++corner) {
            const double yb = double(cell[b] + (corner & 1)), yc = double(cell[c] + (corner >> 1));
            const double ta = (d - n[b] * yb - n[c] * yc) / n[a];
            tmin = std::min(tmin, ta);
            tmax = std::max(tmax, ta);
          }
          from = std::max(from, std::int64_t(std::floor(tmin - slack)));
          to = std::min(to, std::int64_t(std::floor(tmax + slack)));
        }
        for (cell[a] = from; cell[a] <= to; ++cell[a]) {
          const Vec3 centre(double(cell[0]) + 0.5, double(cell[1]) + 0.5, double(cell[2]) + 0.5);
          if (!triangleTouchesBox(p[0] - centre, p[1] - centre, p[2] - centre, kHalf)) continue;
          for (int k = 0; k < 8; ++k)
            corner(domain.flatIndex(std::int32_t(cell[0] + (k & 1)), std::int32_t(cell[1] + ((k >> 1) & 1)),
                                    std::int32_t(cell[2] + (k >> 2))));
        }
      }
  }
}

}  // namespace

std::vector<std::uint8_t> surfaceCellCorners(const Cage& cage, const BakeDomain& domain) {
  std::vector<std::uint8_t> mark(std::size_t(domain.sampleCount()), 0);
  forEachSurfaceCellCorner(cage, domain, [&](std::int64_t s) { mark[std::size_t(s)] = 1; });
  return mark;
}

std::vector<std::int64_t> surfaceCellCornerSamples(const Cage& cage, const BakeDomain& domain) {
  std::vector<std::int64_t> out;
  std::size_t unique = 0;
  const auto compact = [&] {
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    unique = out.size();
  };
  // Neighbouring cells share corners (~8 repeats each): compact whenever the list doubles.
  forEachSurfaceCellCorner(cage, domain, [&](std::int64_t s) {
    out.push_back(s);
    if (out.size() >= 2 * unique + (1u << 20)) compact();
  });
  compact();
  return out;
}

}  // namespace cagebake
