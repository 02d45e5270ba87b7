// Bound harmonic weights near the cage (runtime/binder.h, docs/runtime.md "Near the surface"):
// the hat values on the cage faces, >= 0 everywhere inside, partition of unity and linear
// precision, continuity across the blend boundary, on convex and non-convex cages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/binder.h"
#include "runtime_surface_probes.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::bindAll;
using testing::denseRow;
using testing::facePoints;
using testing::inwardNormal;
using testing::maxDifference;
using testing::OnFace;
using testing::TestBake;
using testing::testBake;

struct SurfaceCase {
  const char* name;
  TriangleMesh mesh;
  int resolution;
};

// Convex (cube, octahedron, tetrahedron) and non-convex (L prism: a re-entrant edge; U prism:
// limbs 0.05 apart, under 2 voxels; blob: curved, concave and convex) cages.
std::vector<SurfaceCase> surfaceCases() {
  return {{"cube", testing::cubeMesh(), 24},          {"octahedron", testing::octahedronMesh(), 32},
          {"tetrahedron", testing::tetrahedronMesh(), 32}, {"l_prism", testing::lPrismMesh(), 32},
          {"u_prism", testing::uPrismMesh(), 32},     {"blob162", testing::blobMesh(3), 24}};
}

TEST(RuntimeSurface, WeightsOnTheCageAreTheHatValues) {
  for (const SurfaceCase& c : surfaceCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const std::size_t V = b.cage.vertexCount();
    std::vector<Vec3> points;
    std::vector<OnFace> faces;
    testing::pointsOnFaces(b.cage, 400, 40, 41, points, faces);  // up to 1e-6 x diagonal inside: the bar's "on the face"
    ASSERT_GT(points.size(), 1000u) << c.name;
    const HarmonicBinding bound = bindAll(b, points);
    double worst = 0.0, worstBefore = 0.0;
    std::vector<double> raw(V);
    for (std::size_t p = 0; p < points.size(); ++p) {
      ASSERT_FALSE(bound.flags[p] & kPointExtended) << c.name << " point " << p;
      const std::vector<double> hat = testing::hatRow(b.cage, faces[p]);
      const std::vector<double> w = denseRow(bound.weights, p, V);
      const double present = sampleBakeWeights(b.file.samples(), points[p], raw.data());
      for (std::size_t i = 0; i < V; ++i) {
        worst = std::max(worst, std::fabs(w[i] - hat[i]));
        worstBefore = std::max(worstBefore, std::fabs(raw[i] / present - hat[i]));
      }
    }
    EXPECT_LE(worst, 1e-4) << c.name;
    std::printf("[ figures  ] %s at %d: max |w - hat| on the faces %.2e (plain trilinear: %.2e), %zu points\n", c.name,
                c.resolution, worst, worstBefore, points.size());
  }
}

TEST(RuntimeSurface, WeightsInsideAreNonNegativeAndReproduceThePoint) {
  for (const SurfaceCase& c : surfaceCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const std::size_t V = b.cage.vertexCount();
    const double h = b.file.layout().voxelSize;
    // Within one voxel of the faces, edges and vertices (and up to 3 voxels: the blend's
    // inner boundary at 2), and anywhere inside.
    const std::vector<Vec3> points = testing::pointsNearFaces(b.cage, h, 1000, 700, 50, 1.0);
    const HarmonicBinding bound = bindAll(b, points);
    testing::RowChecks checks;
    double minBefore = 0.0;
    std::size_t inside = 0;
    std::vector<double> raw(V);
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (bound.flags[p] & kPointExtended) continue;  // the bake's inside test disagrees within 1e-9: none expected
      ++inside;
      checks.add(bound.weights, p, b.cage, points[p]);
      const double present = sampleBakeWeights(b.file.samples(), points[p], raw.data());
      for (double r : raw) minBefore = std::min(minBefore, r / present);
    }
    EXPECT_EQ(inside, points.size()) << c.name;
    EXPECT_EQ(checks.nonFinite, 0u) << c.name;
    EXPECT_GE(checks.minW, -1e-7) << c.name;
    EXPECT_LE(checks.maxUnity, 1e-12) << c.name;
    EXPECT_LE(checks.maxLinear, 1e-5) << c.name;
    std::printf("[ figures  ] %s at %d: min w %.2e (plain trilinear %.2e), max |sum w - 1| %.2e, linear error / "
                "diagonal %.2e, %zu points\n",
                c.name, c.resolution, checks.minW, minBefore, checks.maxUnity, checks.maxLinear, points.size());
  }
}

// Across the blend's inner boundary (distance delta = 2 voxels, where the plain trilinear
// weights take over) and at the surface (where the hats do), a tiny step changes the weights by
// a tiny amount.
TEST(RuntimeSurface, WeightsAreContinuousAcrossTheBlendBoundaryAndAtTheSurface) {
  for (const SurfaceCase& c : surfaceCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const std::size_t V = b.cage.vertexCount();
    const double delta = 2.0 * b.file.layout().voxelSize, eta = 1e-9 * b.cage.diagonal;
    std::vector<Vec3> points;
    std::vector<OnFace> faces;
    for (const OnFace& f : facePoints(b.cage, 600, 0, 60)) {
      const Vec3 n = inwardNormal(b.cage, f.triangle);
      const Vec3 in = f.point + (delta - eta) * n, out = f.point + (delta + eta) * n;
      // Only where f.point is the closest point of the cage to both (the face's own line).
      if (std::fabs(testing::distanceToSurface(b.cage, in) - (delta - eta)) > 1e-3 * eta ||
          std::fabs(testing::distanceToSurface(b.cage, out) - (delta + eta)) > 1e-3 * eta)
        continue;
      if (testing::windingNumber(b.cage, in) < 0.5) continue;
      points.insert(points.end(), {in, out, f.point + eta * n, f.point + 2.0 * eta * n});
      faces.push_back(f);
    }
    ASSERT_GT(faces.size(), 50u) << c.name;
    const HarmonicBinding bound = bindAll(b, points);
    double boundaryJump = 0.0, surfaceJump = 0.0;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto w = [&](std::size_t k) { return denseRow(bound.weights, 4 * f + k, V); };
      EXPECT_TRUE(bound.flags[4 * f] & kPointNearSurface) << c.name;
      EXPECT_FALSE(bound.flags[4 * f + 1] & kPointNearSurface) << c.name;
      boundaryJump = std::max(boundaryJump, maxDifference(w(0), w(1)));
      surfaceJump = std::max(surfaceJump, maxDifference(w(2), w(3)));
    }
    // Weights change by at most ~|grad w| x step: 2 eta / voxel ~ 1e-7 here.
    EXPECT_LE(boundaryJump, 1e-6) << c.name;
    EXPECT_LE(surfaceJump, 1e-6) << c.name;
    std::printf("[ figures  ] %s at %d: largest change over a step of %.0e x diagonal: %.2e across the blend boundary, "
                "%.2e at the surface (%zu faces points)\n",
                c.name, c.resolution, eta / b.cage.diagonal, boundaryJump, surfaceJump, faces.size());
  }
}

// Random pairs x, x + step (1e-9 x diagonal, random direction) within 2.5 voxels of the faces,
// edges and vertices: the weights move by ~|grad w| x step, nowhere by a jump.
TEST(RuntimeSurface, WeightsAreContinuousNearTheSurface) {
  for (const SurfaceCase& c : surfaceCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const std::size_t V = b.cage.vertexCount();
    const double h = b.file.layout().voxelSize, eta = 1e-9 * b.cage.diagonal;
    std::mt19937_64 rng(70);
    std::uniform_real_distribution<double> u(0.0, 1.0), g(-1.0, 1.0);
    std::vector<Vec3> points;
    for (int mode = 0; mode < 3; ++mode)
      for (const OnFace& f : facePoints(b.cage, 3000, mode, 71 + unsigned(mode))) {
        const Vec3 x = f.point + (2.0 * h * u(rng)) * inwardNormal(b.cage, f.triangle) + (0.5 * h) * Vec3{g(rng), g(rng), g(rng)};
        const Vec3 step = eta * normalized(Vec3{g(rng), g(rng), g(rng)});
        if (testing::windingNumber(b.cage, x) < 0.5 || testing::windingNumber(b.cage, x + step) < 0.5) continue;
        points.insert(points.end(), {x, x + step});
      }
    ASSERT_GT(points.size(), 4000u) << c.name;
    const double worst = testing::largestPairChange(bindAll(b, points), points.size(), V);
    EXPECT_LE(worst, 1e-5) << c.name;
    std::printf("[ figures  ] %s at %d: largest change over a random step of 1e-9 x diagonal near the surface: %.2e "
                "(%zu pairs)\n", c.name, c.resolution, worst, points.size() / 2);
  }
}

// The medial surface of a cage edge (points equally near both faces) is where the closest point
// jumps from one face to the other. Every level of the walk averages the lines of the faces
// nearly as near, so there is no jump: the weights change by about |grad w| x step (below 1e-6
// here). With the partition at the first level only, the deeper levels' switches showed up to
// 6.7e-3 on the blob at 24 and 7.6e-4 beside the U prism's slot.
TEST(RuntimeSurface, MedialSurfacesOfCageEdgesShowNoJump) {
  for (const SurfaceCase& c : surfaceCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const std::size_t V = b.cage.vertexCount();
    const double h = b.file.layout().voxelSize, eta = 1e-9 * b.cage.diagonal;
    std::vector<Vec3> points;
    testing::forEachSharedEdge(b.cage, [&](std::size_t t1, std::size_t t2, const std::uint32_t* shared, std::uint32_t) {
      const Vec3 nA = inwardNormal(b.cage, std::uint32_t(t1)), nB = inwardNormal(b.cage, std::uint32_t(t2));
      if (dot(nA, nB) > 0.999) return;  // the two halves of a quad
      const Vec3 bisector = normalized(nA + nB), across = normalized(nA - nB);
      const Vec3 e = 0.5 * (b.cage.vertices[shared[0]] + b.cage.vertices[shared[1]]);
      for (double depth : {0.1, 0.3, 0.5, 0.7, 0.9, 1.2, 1.6}) {
        const Vec3 x = e + (depth * h) * bisector;
        if (testing::windingNumber(b.cage, x) < 0.5) continue;
        points.insert(points.end(), {x + eta * across, x - eta * across});
      }
    });
    ASSERT_GT(points.size(), 40u) << c.name;
    const double worst = testing::largestPairChange(bindAll(b, points), points.size(), V);
    EXPECT_LE(worst, 5e-6) << c.name;
    std::printf("[ figures  ] %s at %d: largest change across the medial surface of an edge (step 2e-9 x diagonal): %.2e "
                "(%zu pairs)\n", c.name, c.resolution, worst, points.size() / 2);
  }
}

}  // namespace
}  // namespace cagebake
