#include "cagebake/grids/cage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <tuple>

#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"
#include "fnv_hash.h"
#include "self_intersection.h"

namespace cagebake {
namespace {

// One directed use of an undirected edge by a triangle.
struct EdgeUse {
  std::uint32_t lo, hi;   // sorted vertex indices
  std::uint32_t triangle;
  bool forward;           // the triangle runs lo -> hi
};

std::string formatVec(const Vec3& v) {
  return "(" + formatDouble(v.x, 17) + ", " + formatDouble(v.y, 17) + ", " + formatDouble(v.z, 17) + ")";
}

class CageBuilder {
 public:
  CageBuilder(TriangleMesh mesh, const std::string& file, const std::vector<std::uint32_t>& faceOfTriangle)
      : mesh_(std::move(mesh)), file_(file), faceOf_(faceOfTriangle) {}

  Cage build() {
    checkCounts();
    checkFinite();
    checkIndices();
    computeBounds();
    checkDegenerate();
    collectEdges();
    checkEdges();
    checkFolds();
    checkVertexFans();
    checkSelfIntersection();
    checkOrientation();
    return finish();
  }

 private:
  [[noreturn]] void fail(const std::string& what, const std::string& hint = {}) const {
    throw Error(ExitCode::DataError, file_, what, hint);
  }

  std::string triangleName(std::uint32_t t) const {
    std::string s = "triangle " + std::to_string(t);
    if (t < faceOf_.size()) s += " (face " + std::to_string(faceOf_[t]) + " in the file)";
    return s;
  }

  void checkCounts() const {
    if (mesh_.points.empty()) fail("no vertices: not a mesh");
    if (mesh_.triangles.empty()) fail("no faces: a cage must be a closed triangle or polygon mesh");
    if (mesh_.points.size() < 4)
      fail("a cage needs at least 4 vertices, this one has " + std::to_string(mesh_.points.size()));
  }

  void checkFinite() const {
    for (std::size_t i = 0; i < mesh_.points.size(); ++i)
      if (!isFinite(mesh_.points[i]))
        fail("vertex " + std::to_string(i) + " has a non-finite coordinate " + formatVec(mesh_.points[i]));
  }

  void checkIndices() const {
    const std::size_t n = mesh_.points.size();
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t)
      for (std::uint32_t v : mesh_.triangles[t])
        if (v >= n)
          fail(triangleName(static_cast<std::uint32_t>(t)) + " references vertex " + std::to_string(v) +
               " but there are only " + std::to_string(n) + " vertices");
  }

  void computeBounds() {
    referenced_.assign(mesh_.points.size(), 0);
    for (const Triangle& t : mesh_.triangles)
      for (std::uint32_t v : t) referenced_[v] = 1;
    const Bounds bounds = referencedBounds(mesh_.points, mesh_.triangles);
    lo_ = bounds.lo;
    hi_ = bounds.hi;
    // hypot: neither overflows nor underflows where the squares would (a cage scaled by 1e200
    // or 1e-200), so the size check below names the size.
    const Vec3 size = hi_ - lo_;
    const double extent = std::hypot(size.x, size.y, size.z);
    if (!(extent > 0.0)) fail("all vertices coincide: the cage has no extent");
    if (!(extent >= CageTolerances::minDiagonal && extent <= CageTolerances::maxDiagonal)) {
      // the range as CageTolerances states it
      fail("the cage's bounding-box diagonal " + formatDouble(extent, 3) + " is outside the supported range [1e-30, 1e30]",
           "rescale the cage (and its model) into that range");
    }
    diagonal_ = bounds.diagonal();
  }

  void checkDegenerate() const {
    const double limit = CageTolerances::degenerateArea * diagonal_ * diagonal_;
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t) {
      const Triangle& tri = mesh_.triangles[t];
      const Vec3& a = mesh_.points[tri[0]];
      const double twiceArea = norm(cross(mesh_.points[tri[1]] - a, mesh_.points[tri[2]] - a));
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || !(twiceArea > limit))
        fail(triangleName(static_cast<std::uint32_t>(t)) + " is degenerate (zero area)",
             "remove the face or move its vertices apart");
    }
  }

  void collectEdges() {
    uses_.reserve(mesh_.triangles.size() * 3);
    for (std::uint32_t t = 0; t < mesh_.triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = mesh_.triangles[t][k], b = mesh_.triangles[t][(k + 1) % 3];
        uses_.push_back({std::min(a, b), std::max(a, b), t, a < b});
      }
    std::sort(uses_.begin(), uses_.end(), [](const EdgeUse& x, const EdgeUse& y) {
      return std::tie(x.lo, x.hi, x.triangle) < std::tie(y.lo, y.hi, y.triangle);
    });
  }

  // Groups of uses of the same undirected edge, in sorted edge order.
  template <class F>
  void forEachEdgeGroup(F&& f) const {
    for (std::size_t i = 0; i < uses_.size();) {
      std::size_t j = i + 1;
      while (j < uses_.size() && uses_[j].lo == uses_[i].lo && uses_[j].hi == uses_[i].hi) ++j;
      f(i, j);
      i = j;
    }
  }

  void checkEdges() const {
    // Report problems in the order: open edges, non-manifold edges, orientation, so that
    // the most basic defect is named first.
    auto edgeName = [&](std::size_t i) {
      return "edge (" + std::to_string(uses_[i].lo) + ", " + std::to_string(uses_[i].hi) + ")";
    };
    forEachEdgeGroup([&](std::size_t i, std::size_t j) {
      if (j - i == 1)
        fail("open boundary: " + edgeName(i) + " belongs only to " + triangleName(uses_[i].triangle),
             "a cage must be closed (watertight); fill the hole");
    });
    forEachEdgeGroup([&](std::size_t i, std::size_t j) {
      if (j - i > 2) {
        std::string list;
        for (std::size_t k = i; k < j; ++k) list += (k > i ? ", " : "") + std::to_string(uses_[k].triangle);
        fail("non-manifold " + edgeName(i) + " is shared by " + std::to_string(j - i) + " triangles (" + list + ")");
      }
    });
    forEachEdgeGroup([&](std::size_t i, std::size_t) {
      if (uses_[i].forward == uses_[i + 1].forward)
        fail("inconsistent orientation: " + triangleName(uses_[i].triangle) + " and " +
                 triangleName(uses_[i + 1].triangle) + " run " + edgeName(i) + " in the same direction",
             "reverse the vertex order of one of them so that all faces are counter-clockwise seen from outside");
    });
  }

  // Two triangles sharing an edge that lie in one plane on the same side of it overlap: the
  // surface folds back onto itself there (e.g. a face triangulated with overlapping triangles),
  // so the boundary data is two-valued and no interior is bounded by it. Checked per edge
  // (every edge has exactly two triangles by now): the far vertex of the second triangle is in
  // the first one's plane (|height| <= 1e-9 of its distance from the edge) and on its side.
  void checkFolds() const {
    forEachEdgeGroup([&](std::size_t i, std::size_t) {
      const std::uint32_t t1 = uses_[i].triangle, t2 = uses_[i + 1].triangle;
      const Vec3& a = mesh_.points[uses_[i].lo];
      const Vec3 edge = mesh_.points[uses_[i].hi] - a;
      auto farVertex = [&](std::uint32_t t) {
        for (std::uint32_t v : mesh_.triangles[t])
          if (v != uses_[i].lo && v != uses_[i].hi) return mesh_.points[v];
        return a;
      };
      // Offsets of the far vertices from the edge line, perpendicular to it.
      auto offset = [&](const Vec3& c) { return (c - a) - (dot(c - a, edge) / dot(edge, edge)) * edge; };
      const Vec3 u1 = offset(farVertex(t1)), u2 = offset(farVertex(t2));
      const Vec3 normal = cross(edge, u1);
      const double height = dot(normal, u2) / norm(normal);
      if (std::abs(height) <= 1e-9 * norm(u2) && dot(u1, u2) > 0.0)
        fail("the surface folds onto itself at edge (" + std::to_string(uses_[i].lo) + ", " + std::to_string(uses_[i].hi) +
                 "): " + triangleName(t1) + " and " + triangleName(t2) + " overlap in one plane",
             "re-triangulate that face so that its triangles do not overlap");
    });
  }

  void checkSelfIntersection() const {
    if (const auto pair = findCrossingTriangles(mesh_.points, mesh_.triangles, diagonal_))
      fail("the surface intersects itself: " + triangleName(pair->first) + " and " + triangleName(pair->second) + " cross",
           "move the faces apart: a cage must be a simple closed surface");
  }

  void checkVertexFans() const {
    // With every edge shared by exactly two triangles, a vertex is manifold iff the link
    // edges (opposite edges of its incident triangles) form a single cycle.
    const std::size_t n = mesh_.points.size();
    std::vector<std::uint32_t> offsets(n + 1, 0);
    for (const Triangle& t : mesh_.triangles)
      for (std::uint32_t v : t) ++offsets[v + 1];
    std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
    std::vector<std::array<std::uint32_t, 2>> link(offsets[n]);
    std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (const Triangle& t : mesh_.triangles)
      for (int k = 0; k < 3; ++k) link[fill[t[k]]++] = {t[(k + 1) % 3], t[(k + 2) % 3]};

    std::vector<std::uint32_t> parent;
    for (std::uint32_t v = 0; v < n; ++v) {
      const std::uint32_t begin = offsets[v], end = offsets[v + 1];
      if (begin == end) continue;
      // Union-find over the link vertices of v (few: the fan size).
      std::vector<std::uint32_t> nodes;
      for (std::uint32_t k = begin; k < end; ++k) {
        nodes.push_back(link[k][0]);
        nodes.push_back(link[k][1]);
      }
      std::sort(nodes.begin(), nodes.end());
      nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
      parent.resize(nodes.size());
      std::iota(parent.begin(), parent.end(), 0u);
      auto find = [&](std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
      };
      auto indexOf = [&](std::uint32_t w) {
        return static_cast<std::uint32_t>(std::lower_bound(nodes.begin(), nodes.end(), w) - nodes.begin());
      };
      std::size_t components = nodes.size();
      for (std::uint32_t k = begin; k < end; ++k) {
        const std::uint32_t a = find(indexOf(link[k][0])), b = find(indexOf(link[k][1]));
        if (a != b) {
          parent[a] = b;
          --components;
        }
      }
      if (components != 1)
        fail("non-manifold vertex " + std::to_string(v) + ": its faces form " + std::to_string(components) +
                 " separate fans",
             "split the vertex or remove the touching part");
    }
  }

  void checkOrientation() const {
    // Signed volume per connected component (components via union-find over triangles).
    const std::size_t nt = mesh_.triangles.size();
    std::vector<std::uint32_t> parent(nt);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    forEachEdgeGroup([&](std::size_t i, std::size_t) {
      const std::uint32_t a = find(uses_[i].triangle), b = find(uses_[i + 1].triangle);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    });
    const Vec3 centre = 0.5 * (lo_ + hi_);
    std::vector<double> volume(nt, 0.0);
    for (std::uint32_t t = 0; t < nt; ++t) {
      const Triangle& tri = mesh_.triangles[t];
      volume[find(t)] += det(mesh_.points[tri[0]] - centre, mesh_.points[tri[1]] - centre,
                             mesh_.points[tri[2]] - centre) / 6.0;
    }
    const double flat = 1e-12 * diagonal_ * diagonal_ * diagonal_;
    for (std::uint32_t t = 0; t < nt; ++t) {
      if (find(t) != t) continue;
      const std::string v = formatDouble(volume[t], 6);
      if (std::abs(volume[t]) <= flat)
        fail("the surface containing " + triangleName(t) + " encloses no volume (signed volume " + v + ")");
      if (volume[t] < 0.0)
        fail("the cage is oriented inward: the surface containing " + triangleName(t) +
                 " has negative signed volume " + v,
             "reverse the vertex order of every face (flip the normals) so that faces are counter-clockwise "
             "seen from outside");
    }
  }

  Cage finish() {
    Cage cage;
    cage.vertices = std::move(mesh_.points);
    cage.triangles = std::move(mesh_.triangles);
    cage.boundsMin = lo_;
    cage.boundsMax = hi_;
    cage.diagonal = diagonal_;
    for (std::uint32_t i = 0; i < referenced_.size(); ++i)
      if (!referenced_[i]) cage.unreferencedVertices.push_back(i);

    const std::size_t nt = cage.triangles.size();
    cage.normals.resize(nt);
    cage.areas.resize(nt);
    for (std::size_t t = 0; t < nt; ++t) {
      const Triangle& tri = cage.triangles[t];
      const Vec3 c = cross(cage.vertices[tri[1]] - cage.vertices[tri[0]], cage.vertices[tri[2]] - cage.vertices[tri[0]]);
      cage.normals[t] = normalized(c);
      cage.areas[t] = 0.5 * norm(c);
    }

    cage.triangleEdges.resize(nt);
    cage.triangleEdgeSigns.resize(nt);
    forEachEdgeGroup([&](std::size_t i, std::size_t j) {
      const auto e = static_cast<std::uint32_t>(cage.edges.size());
      cage.edges.push_back({uses_[i].lo, uses_[i].hi});
      Vec3 sum;
      for (std::size_t k = i; k < j; ++k) {
        const std::uint32_t t = uses_[k].triangle;
        const Triangle& tri = cage.triangles[t];
        for (int s = 0; s < 3; ++s) {
          const std::uint32_t a = tri[s], b = tri[(s + 1) % 3];
          if (std::min(a, b) == uses_[k].lo && std::max(a, b) == uses_[k].hi) {
            cage.triangleEdges[t][s] = e;
            cage.triangleEdgeSigns[t][s] = static_cast<std::int8_t>(a < b ? 1 : -1);
          }
        }
        sum += cage.normals[t];
      }
      cage.edgePseudoNormals.push_back(normalized(sum));
    });

    cage.vertexPseudoNormals.assign(cage.vertices.size(), Vec3{});
    for (std::size_t t = 0; t < nt; ++t) {
      const Triangle& tri = cage.triangles[t];
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = cage.vertices[tri[k]];
        const double angle = angleBetween(cage.vertices[tri[(k + 1) % 3]] - p, cage.vertices[tri[(k + 2) % 3]] - p);
        cage.vertexPseudoNormals[tri[k]] += angle * cage.normals[t];
      }
    }
    for (Vec3& n : cage.vertexPseudoNormals) n = normalized(n);
    return cage;
  }

  TriangleMesh mesh_;
  std::string file_;
  std::vector<std::uint32_t> faceOf_;
  std::vector<char> referenced_;
  std::vector<EdgeUse> uses_;
  Vec3 lo_, hi_;
  double diagonal_ = 0.0;
};

}  // namespace

Cage makeCage(TriangleMesh mesh, const std::string& file, const std::vector<std::uint32_t>& faceOfTriangle) {
  return CageBuilder(std::move(mesh), file, faceOfTriangle).build();
}

std::string cageFingerprint(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles) {
  detail::Fnv1a64 h;
  h.bytes("cagebake-cage-v1", 16);
  h.u64(vertices.size());
  h.u64(triangles.size());
  for (const Triangle& t : triangles)
    for (std::uint32_t v : t) h.u32(v);
  for (const Vec3& p : vertices) {
    h.f64(p.x);
    h.f64(p.y);
    h.f64(p.z);
  }
  return h.hex();
}

std::string topologyFingerprint(std::size_t vertexCount, const std::vector<Triangle>& triangles) {
  detail::Fnv1a64 h;
  h.bytes("cagebake-topo-v1", 16);
  h.u64(vertexCount);
  h.u64(triangles.size());
  for (const Triangle& t : triangles)
    for (std::uint32_t v : t) h.u32(v);
  return h.hex();
}

std::vector<std::string> cageWarnings(const Cage& cage) {
  std::vector<std::string> out;
  if (!cage.unreferencedVertices.empty())
    out.push_back(std::to_string(cage.unreferencedVertices.size()) +
                  " unreferenced vertices (first: vertex " + std::to_string(cage.unreferencedVertices.front()) +
                  "); they get zero weight");
  return out;
}

}  // namespace cagebake
