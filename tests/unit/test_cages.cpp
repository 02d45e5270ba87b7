#include "test_cages.h"

#include <cmath>
#include <map>
#include <stdexcept>

#include "cagebake/grids/triangle_geometry.h"

namespace cagebake::testing {
namespace {

TriangleMesh fromLists(std::vector<Vec3> points, std::vector<Triangle> triangles) {
  TriangleMesh m;
  m.points = std::move(points);
  m.triangles = std::move(triangles);
  return m;
}

double cross2(const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// Ear clipping for a simple counter-clockwise polygon.
std::vector<Triangle> earClip(const std::vector<std::array<double, 2>>& poly) {
  std::vector<std::uint32_t> idx(poly.size());
  for (std::uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::vector<Triangle> out;
  while (idx.size() > 3) {
    bool clipped = false;
    for (std::size_t k = 0; k < idx.size() && !clipped; ++k) {
      const std::uint32_t a = idx[(k + idx.size() - 1) % idx.size()], b = idx[k], c = idx[(k + 1) % idx.size()];
      if (cross2(poly[a], poly[b], poly[c]) <= 0) continue;
      bool empty = true;
      for (std::uint32_t q : idx) {
        if (q == a || q == b || q == c) continue;
        if (cross2(poly[a], poly[b], poly[q]) >= 0 && cross2(poly[b], poly[c], poly[q]) >= 0 &&
            cross2(poly[c], poly[a], poly[q]) >= 0)
          empty = false;
      }
      if (!empty) continue;
      out.push_back({a, b, c});
      idx.erase(idx.begin() + static_cast<long>(k));
      clipped = true;
    }
    if (!clipped) throw std::runtime_error("ear clipping failed");
  }
  out.push_back({idx[0], idx[1], idx[2]});
  return out;
}

}  // namespace

TriangleMesh tetrahedronMesh() {
  return fromLists({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}

TriangleMesh cubeMesh() {
  std::vector<Vec3> p;
  for (int i = 0; i < 8; ++i) p.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  // Quads counter-clockwise from outside, split along a diagonal.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<Triangle> t;
  for (const auto& q : quads) {
    t.push_back({std::uint32_t(q[0]), std::uint32_t(q[1]), std::uint32_t(q[2])});
    t.push_back({std::uint32_t(q[0]), std::uint32_t(q[2]), std::uint32_t(q[3])});
  }
  return fromLists(p, t);
}

TriangleMesh octahedronMesh() {
  return fromLists({{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}},
                   {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}});
}

TriangleMesh extrudePolygon(const std::vector<std::array<double, 2>>& polygon, double height) {
  const auto n = static_cast<std::uint32_t>(polygon.size());
  std::vector<Vec3> p;
  for (const auto& q : polygon) p.push_back({q[0], q[1], 0.0});
  for (const auto& q : polygon) p.push_back({q[0], q[1], height});
  std::vector<Triangle> t;
  for (const Triangle& e : earClip(polygon)) {
    t.push_back({e[0], e[2], e[1]});              // bottom, facing -z
    t.push_back({e[0] + n, e[1] + n, e[2] + n});  // top, facing +z
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    t.push_back({i, j, j + n});
    t.push_back({i, j + n, i + n});
  }
  return fromLists(p, t);
}

TriangleMesh lPrismMesh() { return extrudePolygon({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 0.8); }

TriangleMesh uPrismMesh() {
  return extrudePolygon({{0, 0}, {2.05, 0}, {2.05, 2}, {1.05, 2}, {1.05, 0.5}, {1.0, 0.5}, {1.0, 2}, {0, 2}}, 1.0);
}

TriangleMesh thinCombMesh() {
  return extrudePolygon({{0, 0}, {2, 0}, {2, 0.5}, {1.002, 0.5}, {1.002, 1.8}, {0.998, 1.8}, {0.998, 0.5}, {0, 0.5}}, 0.6);
}

TriangleMesh icosphereMesh(int subdivisions) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> p = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                         {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Triangle> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                             {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (Vec3& v : p) v = normalized(v);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back(normalized(p[a] + p[b]));
      return mid[key] = static_cast<std::uint32_t>(p.size() - 1);
    };
    std::vector<Triangle> next;
    for (const Triangle& f : t) {
      const std::uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.push_back({f[0], a, c});
      next.push_back({f[1], b, a});
      next.push_back({f[2], c, b});
      next.push_back({a, b, c});
    }
    t = std::move(next);
  }
  return fromLists(p, t);
}

TriangleMesh blobMesh(unsigned seed) {
  TriangleMesh m = icosphereMesh(2);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> radius(0.65, 1.35);
  for (Vec3& p : m.points) p = radius(rng) * p;
  return m;
}

Vec3 applyTransform(const Vec3& x, double scale, const Vec3& angles, const Vec3& translation) {
  auto rot = [](Vec3 v, int axis, double a) {
    const double c = std::cos(a), s = std::sin(a);
    if (axis == 0) return Vec3{v.x, c * v.y - s * v.z, s * v.y + c * v.z};
    if (axis == 1) return Vec3{c * v.x + s * v.z, v.y, -s * v.x + c * v.z};
    return Vec3{c * v.x - s * v.y, s * v.x + c * v.y, v.z};
  };
  return scale * rot(rot(rot(x, 0, angles.x), 1, angles.y), 2, angles.z) + translation;
}

TriangleMesh transformed(TriangleMesh mesh, double scale, const Vec3& angles, const Vec3& translation) {
  for (Vec3& p : mesh.points) p = applyTransform(p, scale, angles, translation);
  return mesh;
}

const std::vector<NamedCage>& allCages() {
  static const std::vector<NamedCage> cages = [] {
    struct Source {
      const char* name;
      TriangleMesh mesh;
      bool convex;
    };
    std::vector<Source> sources = {{"tetrahedron", tetrahedronMesh(), true}, {"cube", cubeMesh(), true},
                                   {"octahedron", octahedronMesh(), true},   {"l_prism", lPrismMesh(), false},
                                   {"u_prism", uPrismMesh(), false},         {"thin_comb", thinCombMesh(), false},
                                   {"icosphere162", icosphereMesh(2), true},
                                   {"blob162", blobMesh(3), false}};
    std::vector<NamedCage> out;
    for (auto& s : sources) {
      out.push_back({s.name, makeCage(s.mesh, s.name), s.convex});
      out.push_back({std::string(s.name) + "_moved",
                     makeCage(transformed(s.mesh, 37.5, {0.3, -1.1, 2.0}, {120.0, -45.0, 7.0}), s.name), s.convex});
    }
    return out;
  }();
  return cages;
}

double windingNumber(const Cage& cage, const Vec3& x) {
  double sum = 0.0;
  for (const Triangle& t : cage.triangles) {
    const Vec3 a = cage.vertices[t[0]] - x, b = cage.vertices[t[1]] - x, c = cage.vertices[t[2]] - x;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    sum += 2.0 * std::atan2(det(a, b, c), la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb);
  }
  return sum / (4.0 * 3.14159265358979323846);
}

double distanceToSurface(const Cage& cage, const Vec3& x) {
  double best = HUGE_VAL;
  for (const Triangle& t : cage.triangles) {
    Vec3 bary;
    best = std::min(best, norm(closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary) - x));
  }
  return best;
}

std::vector<Vec3> samplePoints(const Cage& cage, std::size_t count, bool inside, double minDistance, unsigned seed,
                               double grow) {
  std::mt19937_64 rng(seed);
  const Vec3 extent = cage.boundsMax - cage.boundsMin;
  const Vec3 lo = cage.boundsMin - grow * extent;
  const Vec3 size = (1.0 + 2.0 * grow) * extent;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> out;
  for (std::size_t attempts = 0; out.size() < count && attempts < 1000000; ++attempts) {
    const Vec3 x{lo.x + size.x * u(rng), lo.y + size.y * u(rng), lo.z + size.z * u(rng)};
    if ((windingNumber(cage, x) > 0.5) != inside) continue;
    if (distanceToSurface(cage, x) < minDistance * cage.diagonal) continue;
    out.push_back(x);
  }
  return out;
}

}  // namespace cagebake::testing
