// The bars of docs/runtime.md "Near the surface" on held-out cages: tests/bench/surface_cages
// (tests/bench/make_surface_cages.py; the blend was tuned on the cages of
// runtime_surface_test.cpp and the QMVC ones, not these): L and U prisms, a plus-shaped prism
// and a cube less an octant (270-degree edges, a re-entrant vertex), a U on a thin base (lines
// that graze re-entrant edges), a comb whose teeth are thinner than two voxels, a random
// star-shaped blob. Each bakes its cage once (64; the
// 162-vertex blob 48) and checks, with every weight kept:
//   |w - hat| <= 1e-4 at points on the faces (up to 1e-6 x diagonal inside), less the
//     thin-part term below on the comb; min w >= -1e-7, |sum w - 1| <= 1e-12 and linear error
//     <= 1e-5 x diagonal at points within two voxels of faces, edges, vertices and anywhere
//     inside; no jump across the medial surfaces of convex edges, nor across lines that graze a
//     re-entrant edge.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/binder.h"
#include "runtime_surface_probes.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

#ifndef CAGEBAKE_SURFACE_CAGES_DIR
#error "CAGEBAKE_SURFACE_CAGES_DIR: tests/bench/surface_cages"
#endif

namespace cagebake {
namespace {

using testing::bindAll;
using testing::denseRow;
using testing::inwardNormal;
using testing::OnFace;
using testing::TestBake;

struct HeldOut {
  const char* name;
  int resolution;
  bool thin;    // parts thinner than the line: the thin-part term applies
  bool grazes;  // lines from some faces pass re-entrant edges within 8 voxels (probed below)
};

void PrintTo(const HeldOut& c, std::ostream* os) { *os << c.name; }

const TestBake& heldOutBake(const HeldOut& c) {
  const Cage cage = loadCage(std::string(CAGEBAKE_SURFACE_CAGES_DIR) + "/" + c.name + ".obj");
  return testing::testBake(c.name, TriangleMesh{cage.vertices, cage.triangles}, c.resolution);
}

// The first hit of p + t n (t > 0) over every triangle: the cage's thickness along n at p, and
// the hats where the ray leaves (hq); infinity when none.
double thicknessAlong(const Cage& cage, const Vec3& p, const Vec3& n, std::vector<double>& hq) {
  double best = std::numeric_limits<double>::infinity();
  std::fill(hq.begin(), hq.end(), 0.0);
  for (const Triangle& t : cage.triangles) {
    const Vec3 a = cage.vertices[t[0]], e1 = cage.vertices[t[1]] - a, e2 = cage.vertices[t[2]] - a, pv = cross(n, e2);
    const double det = dot(e1, pv);
    if (det == 0.0) continue;
    const Vec3 tv = p - a, qv = cross(tv, e1);
    const double u = dot(tv, pv) / det, v = dot(n, qv) / det, tt = dot(e2, qv) / det;
    if (!(u >= 0 && v >= 0 && u + v <= 1 && tt > 1e-9 * cage.diagonal && tt < best)) continue;
    best = tt;
    std::fill(hq.begin(), hq.end(), 0.0);
    hq[t[0]] += 1 - u - v, hq[t[1]] += u, hq[t[2]] += v;
  }
  return best;
}

// On the faces. Weights linear across a part of thickness T (harmonic coordinates in a slab much
// thinner than it is wide, to leading order: tests/bench/surface_thin_reference.py measures the
// comb's tooth against walk on spheres) differ from the hats h(p) at depth d by (d / T)
// |h(q) - h(p)| (q across the part): 1.2e-4 at 1e-6 x diagonal in the comb's 0.012 teeth. That
// term is the function's; the bar applies to what is left, and on the other cages to the whole.
void checkFaces(const HeldOut& c, const TestBake& b) {
  const std::size_t V = b.cage.vertexCount();
  std::vector<Vec3> points;
  std::vector<OnFace> faces;
  testing::pointsOnFaces(b.cage, 400, 82, 81, points, faces);
  ASSERT_GT(points.size(), 1000u);
  const HarmonicBinding bound = bindAll(b, points);
  double worst = 0.0, beyondThin = 0.0;
  std::vector<double> hq(V);
  for (std::size_t p = 0; p < points.size(); ++p) {
    ASSERT_FALSE(bound.flags[p] & kPointExtended) << "point " << p;
    const std::vector<double> hp = testing::hatRow(b.cage, faces[p]);
    const double T = thicknessAlong(b.cage, faces[p].point, inwardNormal(b.cage, faces[p].triangle), hq);
    const double s = std::isfinite(T) ? norm(points[p] - faces[p].point) / T : 0.0;
    const std::vector<double> w = denseRow(bound.weights, p, V);
    for (std::size_t i = 0; i < V; ++i) {
      worst = std::max(worst, std::fabs(w[i] - hp[i]));
      beyondThin = std::max(beyondThin, std::fabs(w[i] - hp[i]) - s * std::fabs(hq[i] - hp[i]));
    }
  }
  EXPECT_LE(beyondThin, 1e-4);
  if (!c.thin) {
    EXPECT_LE(worst, 1e-4);
  }
  std::printf("[ figures  ] %s at %d: max |w - hat| on the faces %.2e, beyond the thin-part term %.2e (%zu points)\n",
              c.name, c.resolution, worst, beyondThin, points.size());
}

// Within two voxels of faces, edges and vertices (the blend's region), up to three, and anywhere.
void checkInside(const HeldOut& c, const TestBake& b) {
  const std::vector<Vec3> points = testing::pointsNearFaces(b.cage, b.file.layout().voxelSize, 600, 600, 90, 2.0);
  const HarmonicBinding bound = bindAll(b, points);
  testing::RowChecks checks;
  for (std::size_t p = 0; p < points.size(); ++p) {
    ASSERT_FALSE(bound.flags[p] & kPointExtended) << "point " << p;
    checks.add(bound.weights, p, b.cage, points[p]);
  }
  EXPECT_EQ(checks.nonFinite, 0u);
  EXPECT_GE(checks.minW, -1e-7);
  EXPECT_LE(checks.maxUnity, 1e-12);
  EXPECT_LE(checks.maxLinear, 1e-5);
  std::printf("[ figures  ] %s at %d: min w %.2e, max |sum w - 1| %.2e, linear error / diagonal %.2e (%zu points)\n",
              c.name, c.resolution, checks.minW, checks.maxUnity, checks.maxLinear, points.size());
}

// Pairs 2e-9 x diagonal apart across the medial surface of every convex edge (where the closest
// point jumps from one face to the other), at depths 0.05 to 2.5 voxels on the bisector, at 1/4,
// 1/2 and 3/4 of the edge: the weights change by about |grad w| x step there, well below 1e-5.
// (Before the partition at every level of the walk: up to 1.2e-2 on the Ogre at 64.)
void checkMedial(const HeldOut& c, const TestBake& b) {
  const std::size_t V = b.cage.vertexCount();
  const double h = b.file.layout().voxelSize, eta = 1e-9 * b.cage.diagonal;
  std::vector<Vec3> points;
  testing::forEachSharedEdge(b.cage, [&](std::size_t t1, std::size_t t2, const std::uint32_t* shared, std::uint32_t other) {
    const Vec3 nA = inwardNormal(b.cage, std::uint32_t(t1)), nB = inwardNormal(b.cage, std::uint32_t(t2));
    if (dot(nA, nB) > 0.999) return;  // coplanar halves of a quad
    if (!(dot(b.cage.vertices[other] - b.cage.vertices[shared[0]], nA) > 0.0)) return;  // re-entrant
    const Vec3 bisector = normalized(nA + nB), across = normalized(nA - nB);
    for (double along : {0.25, 0.5, 0.75}) {
      const Vec3 e = (1.0 - along) * b.cage.vertices[shared[0]] + along * b.cage.vertices[shared[1]];
      for (double depth : {0.05, 0.2, 0.5, 0.9, 1.3, 1.7, 2.1, 2.5}) {
        const Vec3 x = e + (depth * h) * bisector;
        if (testing::windingNumber(b.cage, x) < 0.5) continue;
        points.insert(points.end(), {x + eta * across, x - eta * across});
      }
    }
  });
  ASSERT_GT(points.size(), 100u);
  const double worst = testing::largestPairChange(bindAll(b, points), points.size(), V);
  EXPECT_LE(worst, 1e-5);
  std::printf("[ figures  ] %s at %d: largest change across a convex edge's medial surface (step 2e-9 x diagonal): "
              "%.2e (%zu pairs)\n", c.name, c.resolution, worst, points.size() / 2);
}

// Lines that graze a re-entrant edge: for every re-entrant edge E and face A whose inward ray
// from a point p of A meets E first, within 8 voxels (the longest line), pairs 1e-9 x diagonal
// apart sideways at x = p + d n (the ray passes E on either side: the first hit jumps from E's
// walls to farther ones), d = 0.1 to 1.5 voxels. Ending the line at the first hit alone jumped
// by 2.8e-2 here on u_thin_base at 64; softReach keeps it continuous.
void checkGrazes(const HeldOut& c, const TestBake& b) {
  const std::size_t V = b.cage.vertexCount();
  const double h = b.file.layout().voxelSize, eta = 1e-9 * b.cage.diagonal;
  const auto& T = b.cage.triangles;
  const auto& X = b.cage.vertices;
  std::vector<double> hq(V);
  std::vector<Vec3> points;
  testing::forEachSharedEdge(b.cage, [&](std::size_t t1, std::size_t t2, const std::uint32_t* shared, std::uint32_t other) {
    if (!(dot(X[other] - X[shared[0]], inwardNormal(b.cage, std::uint32_t(t1))) < -1e-9 * b.cage.diagonal)) return;
    const Vec3 dir = normalized(X[shared[1]] - X[shared[0]]);
    for (double along : {0.25, 0.5, 0.75}) {
      const Vec3 e = (1.0 - along) * X[shared[0]] + along * X[shared[1]];
      for (std::size_t a = 0; a < T.size(); ++a) {
        if (a == t1 || a == t2) continue;
        const Vec3 nA = inwardNormal(b.cage, std::uint32_t(a));
        const double dist = dot(e - X[T[a][0]], nA);
        if (!(dist > h && dist < 8.0 * h)) continue;
        const Vec3 p = e - dist * nA;
        Vec3 bary;
        if (norm(closestPointOnTriangle(p, X[T[a][0]], X[T[a][1]], X[T[a][2]], bary) - p) > 1e-9 * b.cage.diagonal) continue;
        if (std::fabs(thicknessAlong(b.cage, p, nA, hq) - dist) > 1e-6 * b.cage.diagonal) continue;  // E is not met first
        const Vec3 side = cross(dir, nA);
        if (norm(side) < 1e-3) continue;
        const Vec3 u = normalized(side);
        for (double depth : {0.1, 0.5, 1.0, 1.5}) {
          const Vec3 x = p + (depth * h) * nA;
          if (testing::windingNumber(b.cage, x + eta * u) < 0.5 || testing::windingNumber(b.cage, x - eta * u) < 0.5) continue;
          points.insert(points.end(), {x + eta * u, x - eta * u});
        }
      }
    }
  });
  if (c.grazes) {
    ASSERT_GT(points.size(), 10u);
  }
  if (points.empty()) return;
  const double worst = testing::largestPairChange(bindAll(b, points), points.size(), V);
  EXPECT_LE(worst, 1e-5);
  std::printf("[ figures  ] %s at %d: largest change across a line that grazes a re-entrant edge (step 2e-9 x diagonal): "
              "%.2e (%zu pairs)\n", c.name, c.resolution, worst, points.size() / 2);
}

// One test per cage, so that each process bakes its cage once (gtest_discover_tests runs every
// test in a process of its own).
class RuntimeSurfaceHeldOut : public ::testing::TestWithParam<HeldOut> {};

TEST_P(RuntimeSurfaceHeldOut, MeetsTheBarsNearTheCage) {
  const HeldOut& c = GetParam();
  const TestBake& b = heldOutBake(c);
  {
    SCOPED_TRACE("points on the faces");
    checkFaces(c, b);
  }
  {
    SCOPED_TRACE("points inside");
    checkInside(c, b);
  }
  {
    SCOPED_TRACE("medial surfaces of convex edges");
    checkMedial(c, b);
  }
  {
    SCOPED_TRACE("lines that graze re-entrant edges");
    checkGrazes(c, b);
  }
}

INSTANTIATE_TEST_SUITE_P(HeldOutCages, RuntimeSurfaceHeldOut,
                         ::testing::Values(HeldOut{"l_prism_b", 64, false, false}, HeldOut{"u_prism_b", 64, false, false},
                                           HeldOut{"cross_prism", 64, false, false},
                                           HeldOut{"notched_cube", 64, false, false},
                                           HeldOut{"u_thin_base", 64, false, true},
                                           HeldOut{"comb_thin", 64, true, false}, HeldOut{"blob_star", 48, false, false}),
                         [](const ::testing::TestParamInfo<HeldOut>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace cagebake
