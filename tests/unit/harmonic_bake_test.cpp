// The harmonic bake pipeline (bake_domain, cage_voxelizer, exterior_band, harmonic_bake) on the
// property-test cages: exact classification and cuts, the coordinates' defining properties at
// every sample, barycentric coordinates on a tetrahedron, convergence, determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/surface_cells.h"
#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/bake/laplace_system.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::allCages;

// A bake with every vertex's values kept (vertex-major).
struct Baked {
  HarmonicBake bake;
  std::vector<double> w;

  std::size_t count() const { return bake.valued.size(); }
  double at(std::size_t v, std::size_t i) const { return w[v * count() + i]; }
  Vec3 position(std::size_t i) const {
    std::int32_t x, y, z;
    bake.domain.coordinates(bake.valued.samples[i], x, y, z);
    return bake.domain.toWorld(Vec3(x, y, z));
  }
  bool interior(std::size_t i) const { return bake.valued.kind[i] != harmonic::ValuedKind::Band; }

  // Trilinear interpolation of every vertex's weights at p; false if a corner has no value.
  bool sample(const Vec3& p, std::vector<double>& out) const {
    const Vec3 q = bake.domain.toIndex(p);
    const double f[3] = {std::floor(q.x), std::floor(q.y), std::floor(q.z)};
    const double t[3] = {q.x - f[0], q.y - f[1], q.z - f[2]};
    const std::size_t nv = w.size() / count();
    out.assign(nv, 0.0);
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const std::int64_t s = bake.domain.flatIndex(std::int32_t(f[0]) + dx, std::int32_t(f[1]) + dy, std::int32_t(f[2]) + dz);
      const auto it = std::lower_bound(bake.valued.samples.begin(), bake.valued.samples.end(), s);
      if (it == bake.valued.samples.end() || *it != s) return false;
      const std::size_t i = std::size_t(it - bake.valued.samples.begin());
      const double weight = (dx ? t[0] : 1 - t[0]) * (dy ? t[1] : 1 - t[1]) * (dz ? t[2] : 1 - t[2]);
      for (std::size_t v = 0; v < nv; ++v) out[v] += weight * at(v, i);
    }
    return true;
  }
};

Baked bakeOf(const Cage& cage, int resolution, HarmonicBakeOptions options = {}) {
  options.resolution = resolution;
  Baked b;
  b.bake = bakeHarmonic(cage, options, [&](int v, const double* values, const HarmonicBake& bake) {
    if (b.w.empty()) b.w.resize(cage.vertexCount() * bake.valued.size());
    std::copy(values, values + bake.valued.size(), b.w.begin() + std::ptrdiff_t(std::size_t(v) * bake.valued.size()));
  });
  return b;
}

Cage cageOf(const TriangleMesh& mesh) { return makeCage(mesh, "test"); }

// Barycentric coordinates of p in the tetrahedron (a, b, c, d) (Cramer's rule).
std::array<double, 4> tetBarycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double vol = dot(b - a, cross(c - a, d - a));
  const double lb = dot(p - a, cross(c - a, d - a)) / vol;
  const double lc = dot(b - a, cross(p - a, d - a)) / vol;
  const double ld = dot(b - a, cross(c - a, p - a)) / vol;
  return {1 - lb - lc - ld, lb, lc, ld};
}

// Independent segment/triangle test (Moller-Trumbore); true if [p, q] meets the closed triangle.
bool segmentHitsTriangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 d = q - p, e1 = b - a, e2 = c - a;
  const Vec3 h = cross(d, e2);
  const double det = dot(e1, h);
  if (std::fabs(det) < 1e-300) return false;
  const double inv = 1.0 / det;
  const Vec3 s = p - a;
  const double u = dot(s, h) * inv;
  if (u < 0 || u > 1) return false;
  const Vec3 qv = cross(s, e1);
  const double v = dot(d, qv) * inv;
  if (v < 0 || u + v > 1) return false;
  const double t = dot(e2, qv) * inv;
  return t >= 0 && t <= 1;
}

Vec3 sampleWorld(const BakeDomain& d, std::int64_t s) {
  std::int32_t x, y, z;
  d.coordinates(s, x, y, z);
  return d.toWorld(Vec3(x, y, z));
}

const Vec3 kDirection[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

TEST(CageVoxelizer, ClassificationMatchesTheWindingNumber) {
  for (const auto& named : allCages()) {
    for (int resolution : {13, 22}) {
      const BakeDomain d = makeBakeDomain(named.cage, resolution);
      const CageVoxelization vox = voxelizeCage(named.cage, d);
      std::int64_t checked = 0, wrong = 0;
      for (std::int64_t s = 0; s < d.sampleCount(); ++s) {
        const Vec3 p = sampleWorld(d, s);
        if (testing::distanceToSurface(named.cage, p) < 1e-9 * named.cage.diagonal) continue;  // a tie
        const bool inside = testing::windingNumber(named.cage, p) > 0.5;
        wrong += inside != (vox.system.classes[std::size_t(s)] == harmonic::SampleClass::Unknown);
        ++checked;
      }
      EXPECT_EQ(wrong, 0) << named.name << " at " << resolution << " (" << checked << " samples)";
      EXPECT_EQ(vox.repairedSegments, 0) << named.name;
    }
  }
}

// Every cut ends on the cage with the right boundary value; every coupled segment crosses no
// triangle (nothing leaks through walls or gaps thinner than a voxel: the U's limbs are 0.05
// apart, the comb's tooth is 0.004 wide, both below a voxel at these resolutions).
TEST(CageVoxelizer, CutsEndOnTheCageAndCoupledSegmentsCrossNothing) {
  for (const auto& named : allCages()) {
    const Cage& cage = named.cage;
    for (int resolution : {11, 26}) {
      const BakeDomain d = makeBakeDomain(cage, resolution);
      SCOPED_TRACE(named.name + " at " + std::to_string(resolution));
      const CageVoxelization vox = voxelizeCage(cage, d, 0.0);
      const harmonic::LaplaceSystem sys = harmonic::buildLaplaceSystem(vox.system);
      double worstDistance = 0.0, worstValue = 0.0;
      for (const harmonic::Cut& c : vox.system.cuts) {
        const Vec3 p = sampleWorld(d, c.sample) + (c.theta * d.voxelSize) * kDirection[c.direction];
        worstDistance = std::max(worstDistance, testing::distanceToSurface(cage, p));
        Vec3 g;
        const auto& bv = vox.boundaryValues;
        for (std::int64_t e = bv.rowStart[std::size_t(c.valueRow)]; e < bv.rowStart[std::size_t(c.valueRow) + 1]; ++e)
          g += bv.value[std::size_t(e)] * cage.vertices[std::size_t(bv.column[std::size_t(e)])];
        worstValue = std::max(worstValue, norm(g - p));
      }
      // Crossings are exact on the 2^-24-voxel lattice the vertices are snapped to.
      EXPECT_LE(worstDistance, 1e-6 * d.voxelSize) << named.name << " at " << resolution;
      EXPECT_LE(worstValue, 1e-6 * d.voxelSize) << named.name << " at " << resolution;
      std::int64_t crossingCoupled = 0;
      for (std::int32_t i = 0; i < sys.unknownCount; ++i)
        for (int dir = 1; dir < 6; dir += 2) {
          const std::int32_t j = sys.neighbours[std::size_t(6 * i + dir)];
          if (j < 0) continue;
          const Vec3 p = sampleWorld(d, sys.sampleOfUnknown[std::size_t(i)]);
          const Vec3 q = sampleWorld(d, sys.sampleOfUnknown[std::size_t(j)]);
          for (const auto& t : cage.triangles)
            crossingCoupled += segmentHitsTriangle(p, q, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]]);
        }
      EXPECT_EQ(crossingCoupled, 0) << named.name << " at " << resolution;
    }
  }
}

TEST(HarmonicBake, TetrahedronGivesBarycentricCoordinates) {
  const Cage cage = cageOf(testing::tetrahedronMesh());
  const Baked b = bakeOf(cage, 40);
  const auto& v = cage.vertices;
  double worstSample = 0.0;
  for (std::size_t i = 0; i < b.count(); ++i) {
    if (!b.interior(i)) continue;
    const auto l = tetBarycentric(b.position(i), v[0], v[1], v[2], v[3]);
    for (int k = 0; k < 4; ++k) worstSample = std::max(worstSample, std::fabs(b.at(std::size_t(k), i) - l[std::size_t(k)]));
  }
  EXPECT_LE(worstSample, 1e-6);
  // Trilinear sampling at random points inside, also within a voxel of the surface.
  const auto points = testing::samplePoints(cage, 3000, true, 0.0, 7);
  double worstPoint = 0.0;
  std::size_t missing = 0;
  std::vector<double> w;
  for (const Vec3& p : points) {
    if (!b.sample(p, w)) {
      ++missing;
      continue;
    }
    const auto l = tetBarycentric(p, v[0], v[1], v[2], v[3]);
    for (int k = 0; k < 4; ++k) worstPoint = std::max(worstPoint, std::fabs(w[std::size_t(k)] - l[std::size_t(k)]));
  }
  EXPECT_LE(worstPoint, 1e-5);
  EXPECT_EQ(missing, 0u) << "points inside whose trilinear cell lacks a value";
  std::printf("tetrahedron @40: samples %.2e, points %.2e, %zu/%zu points without a full cell\n", worstSample, worstPoint,
              missing, points.size());
}

TEST(SurfaceCells, TriangleBoxTouchIsExactOnTheSeparatingAxes) {
  const double h = 0.5;
  EXPECT_TRUE(triangleTouchesBox({-2, -2, 0}, {2, -2, 0}, {0, 2, 0}, h));           // through the middle
  EXPECT_TRUE(triangleTouchesBox({0.5, 0, 0}, {3, 0, 0}, {3, 1, 0}, h));            // a vertex on a face
  EXPECT_FALSE(triangleTouchesBox({0.6, -1, -1}, {0.6, 1, -1}, {0.6, 0, 2}, h));    // beyond a face
  EXPECT_FALSE(triangleTouchesBox({-3, 0, 0.7}, {3, 0, 0.7}, {0, 3, 0.7}, h));      // parallel, above
  // Bounding boxes overlap, the plane crosses the box, yet an edge-axis cross separates them:
  // a thin triangle passing beside the box's corner (x + y = 1.2 > 1, the corner's x + y).
  EXPECT_FALSE(triangleTouchesBox({1.2, 0, -1}, {0, 1.2, -1}, {0.6, 0.6, 1}, h));
  EXPECT_TRUE(triangleTouchesBox({0.9, 0, -1}, {0, 0.9, -1}, {0.45, 0.45, 1}, h));  // x + y = 0.9 < 1
}

// A skewed tetrahedron's sharp tips: points inside within a voxel of a tip fall in cells whose
// 8 corners are all outside, several samples beyond the last inside one. Those corners are in
// the band (surfaceCellCorners) with linear extrapolated values, so trilinear sampling there
// still gives the barycentric coordinates (without them: errors up to 0.76 at 64).
TEST(HarmonicBake, SharpTetrahedronTipsSampleBarycentric) {
  TriangleMesh mesh;
  mesh.points = {{-0.95342066, 0.12769528, -1.83915864}, {-0.78532366, -0.48714037, 0.62428106},
                 {2.54053474, -1.21137648, -1.57960447}, {-2.54053474, 1.21137648, 1.83915864}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const Cage cage = cageOf(mesh);
  const auto& v = cage.vertices;
  for (int resolution : {32, 64}) {
    const Baked b = bakeOf(cage, resolution);
    EXPECT_EQ(b.bake.stats.unresolvedBand, 0);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double worst = 0.0;
    std::size_t missing = 0;
    std::vector<double> w;
    for (int n = 0; n < 20000; ++n) {
      // Barycentric weights with one vertex dominant: the point lies within ~5% of that tip.
      double l[4];
      const int tip = n % 4;
      const double rest = 0.05 * std::pow(unit(rng), 2.0);
      double spread[3] = {unit(rng), unit(rng), unit(rng)};
      const double total = spread[0] + spread[1] + spread[2] + 1e-300;
      for (int k = 0, j = 0; k < 4; ++k) l[k] = k == tip ? 1.0 - rest : rest * spread[j++] / total;
      const Vec3 p = l[0] * v[0] + l[1] * v[1] + l[2] * v[2] + l[3] * v[3];
      if (!b.sample(p, w)) {
        ++missing;
        continue;
      }
      const auto exact = tetBarycentric(p, v[0], v[1], v[2], v[3]);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, std::fabs(w[std::size_t(k)] - exact[std::size_t(k)]));
    }
    EXPECT_EQ(missing, 0u) << "resolution " << resolution;
    EXPECT_LE(worst, 1e-5) << "resolution " << resolution;
    std::printf("sharp tetrahedron @%d: max |w - barycentric| %.2e near the tips\n", resolution, worst);
  }
}

// Features thinner than half a voxel: a box 150 x 1 x 1 (0.43 voxel thick at 64) has a single
// line of inside samples, and a plate 1 x 1 x 0.006 (0.38 voxel) a single layer; their cuts are
// all within ~0.25 voxel of them, below the ghost weight of pass 1. The thin-ghost and plane
// passes give the ring around them linear-exact values: before them it fell to the neighbour
// mean and trilinear linear precision at inside points was 4.7e-3 / 2.1e-3 x diagonal.
TEST(HarmonicBake, SubHalfVoxelFeaturesKeepLinearPrecisionWhenSampled) {
  struct Case {
    const char* name;
    double sx, sy, sz;
  };
  for (const Case& c : {Case{"box 150:1:1", 150.0, 1.0, 1.0}, Case{"plate 1:1:0.006", 1.0, 1.0, 0.006}}) {
    TriangleMesh mesh = testing::cubeMesh();
    for (auto& p : mesh.points) p = Vec3(p.x * c.sx, p.y * c.sy, p.z * c.sz);
    const Cage cage = cageOf(mesh);
    const Baked b = bakeOf(cage, 64);
    EXPECT_EQ(b.bake.stats.unresolvedBand, 0) << c.name;
    EXPECT_GT(b.bake.stats.thinGhostBand + b.bake.stats.planeBand, 0) << c.name;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> unit(0.02, 0.98);
    double unity = 0.0, linear = 0.0;
    std::size_t missing = 0;
    std::vector<double> w;
    for (int n = 0; n < 4000; ++n) {
      const Vec3 p(unit(rng) * c.sx, unit(rng) * c.sy, unit(rng) * c.sz);
      if (!b.sample(p, w)) {
        ++missing;
        continue;
      }
      double sum = 0.0;
      Vec3 x(0, 0, 0);
      for (std::size_t v = 0; v < cage.vertexCount(); ++v) {
        sum += w[v];
        x = x + w[v] * cage.vertices[v];
      }
      unity = std::max(unity, std::fabs(sum - 1.0));
      linear = std::max(linear, norm(x - p) / cage.diagonal);
    }
    EXPECT_EQ(missing, 0u) << c.name;
    EXPECT_LE(unity, 1e-6) << c.name;
    EXPECT_LE(linear, 1e-5) << c.name;
    std::printf("%s @64: thin-ghost %lld, plane %lld, averaged %lld band samples; trilinear |sum w - 1| %.2e, linear %.2e x diagonal\n",
                c.name, (long long)b.bake.stats.thinGhostBand, (long long)b.bake.stats.planeBand,
                (long long)b.bake.stats.averagedBand, unity, linear);
  }
}

// Oblique plates thinner than a voxel (toward a flat bipyramid's rim, a rotated 0.005 plate):
// the inside samples, where there are any, lie on one side of the plate, and the line passes
// extrapolated them across it. At these points the weights were -0.33 ... 1.42 and -1.03 ... 1.30
// before the wall pass for opposite-sided walls ran ahead of the line passes (it takes both
// faces' exact boundary values), -0.02 ... 0.93 and -0.13 ... 1.00 after. Harmonic coordinates
// lie in [0, 1]; sampled trilinearly inside a feature the grid does not resolve they may leave it
// (an axis-aligned 0.005 plate at 32 reaches -0.17, before and after), hence the bound 0.25.
TEST(HarmonicBake, ObliqueSubVoxelPlatesKeepSampledWeightsNearTheUnitInterval) {
  TriangleMesh bipyramid;
  const int rim = 12;
  const double apex = 0.05, radius = 0.5;
  bipyramid.points = {{0, 0, apex}, {0, 0, -apex}};
  for (int k = 0; k < rim; ++k)
    bipyramid.points.push_back({radius * std::cos(2 * M_PI * k / rim), radius * std::sin(2 * M_PI * k / rim), 0.0});
  for (int k = 0; k < rim; ++k) {
    const std::uint32_t p = std::uint32_t(2 + k), q = std::uint32_t(2 + (k + 1) % rim);
    bipyramid.triangles.push_back({0, p, q});
    bipyramid.triangles.push_back({1, q, p});
  }
  // The unit cube squashed to 0.005 in z and rotated about (1, 2, 3) by 0.7 radians.
  TriangleMesh plate = testing::cubeMesh();
  const Vec3 axis = (1.0 / std::sqrt(14.0)) * Vec3(1, 2, 3);
  const auto rotate = [&](const Vec3& p) {
    const double c = std::cos(0.7), s = std::sin(0.7);
    return c * p + s * cross(axis, p) + (1 - c) * dot(axis, p) * axis;
  };
  for (auto& p : plate.points) p = rotate(Vec3(p.x, p.y, 0.005 * p.z));

  struct Case {
    const char* name;
    const TriangleMesh* mesh;
  };
  for (const Case& c : {Case{"flat bipyramid", &bipyramid}, Case{"rotated plate", &plate}}) {
    const Cage cage = cageOf(*c.mesh);
    const Baked b = bakeOf(cage, 32);
    EXPECT_GT(b.bake.stats.wallBand, 0) << c.name;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(-1.0, 1.0), fraction(0.0, 1.0);
    double lo = 0.0, hi = 0.0;
    int sampled = 0, missing = 0;
    std::vector<double> w;
    while (sampled + missing < 3000) {
      Vec3 p;
      if (c.mesh == &bipyramid) {  // inside the cone over the rim's inscribed circle
        const double inscribed = radius * std::cos(M_PI / rim);
        p = Vec3(inscribed * unit(rng), inscribed * unit(rng), 0.0);
        const double rho = std::sqrt(p.x * p.x + p.y * p.y);
        if (rho >= inscribed) continue;
        p.z = apex * (1.0 - rho / inscribed) * unit(rng);
      } else {
        p = rotate(Vec3(fraction(rng), fraction(rng), 0.005 * fraction(rng)));
      }
      if (!b.sample(p, w)) {
        ++missing;
        continue;
      }
      ++sampled;
      for (double x : w) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
    }
    EXPECT_EQ(missing, 0) << c.name;
    EXPECT_GE(lo, -0.25) << c.name;
    EXPECT_LE(hi, 1.25) << c.name;
    std::printf("%s @32: %lld wall band samples; trilinear weights %.3f ... %.3f at %d inside points\n", c.name,
                (long long)b.bake.stats.wallBand, lo, hi, sampled);
  }
}

// The refined patch around a re-entrant edge (docs/harmonic.md "Re-entrant edges"): the L
// prism's 270-degree edge. Against a refined bake at 3x the resolution, at points 0.1 ... 0.3
// from the edge (1.6 ... 4.8 voxels at 32) and >= 0.06 from every face, the refined bake at 32
// must be clearly closer than the plain one, and keep the defining properties at every interior
// sample. Measured: plain 9.1e-3, refined 5.5e-3 (ratio 0.60; against a plain 96 reference, whose
// own error near the edge is ~1/4 of the plain 32 bake's, 7.4e-3 and 5.9e-3; at 48 against 144:
// 0.50 / 0.69; at 128 against walk on spheres 2.4e-3 -> 5.1e-4, docs).
TEST(HarmonicBake, ReentrantEdgePatchBringsTheWeightsCloserNearTheEdge) {
  const Cage cage = cageOf(testing::lPrismMesh());
  HarmonicBakeOptions plainOptions;
  plainOptions.refineReentrant = false;
  const Baked plain = bakeOf(cage, 32, plainOptions), refined = bakeOf(cage, 32), reference = bakeOf(cage, 96);
  EXPECT_EQ(plain.bake.stats.refinedUnknowns, 0);
  EXPECT_GT(refined.bake.stats.refinedUnknowns, 0);
  EXPECT_GT(refined.bake.stats.refinedSamples, 0);
  EXPECT_EQ(reentrantEdges(cage, 210.0).size(), 1u);

  std::mt19937 rng(11);
  std::uniform_real_distribution<double> radius(0.1, 0.3), angle(0.0, 1.5 * M_PI), height(0.06, 0.74);
  double plainError = 0.0, refinedError = 0.0;
  std::vector<double> wp, wr, wref;
  for (int n = 0; n < 2000; ++n) {
    // Around the edge x = y = 1 through the inside wedge (angles measured from +x, clockwise... the
    // 270 degrees that are not the missing quadrant x > 1, y > 1).
    const double r = radius(rng), a = angle(rng) + 0.5 * M_PI;
    const Vec3 p(1.0 + r * std::cos(a), 1.0 + r * std::sin(a), height(rng));
    if ((p.x > 1.0 && p.y > 1.0) || std::min({p.x, p.y, 2.0 - std::max(p.x, p.y)}) < 0.06) continue;
    if ((p.x > 1.0 && 1.0 - p.y < 0.06) || (p.y > 1.0 && 1.0 - p.x < 0.06)) continue;
    ASSERT_TRUE(plain.sample(p, wp) && refined.sample(p, wr) && reference.sample(p, wref));
    for (std::size_t v = 0; v < cage.vertexCount(); ++v) {
      plainError = std::max(plainError, std::fabs(wp[v] - wref[v]));
      refinedError = std::max(refinedError, std::fabs(wr[v] - wref[v]));
    }
  }
  std::printf("L prism @32 near the re-entrant edge, against a refined bake @96: plain %.2e, refined %.2e (%lld patch unknowns, %lld samples)\n",
              plainError, refinedError, (long long)refined.bake.stats.refinedUnknowns, (long long)refined.bake.stats.refinedSamples);
  EXPECT_LT(refinedError, 0.75 * plainError);

  double unity = 0.0, minimum = 0.0, linear = 0.0;
  for (std::size_t i = 0; i < refined.count(); ++i) {
    if (!refined.interior(i)) continue;
    double sum = 0.0;
    Vec3 x(0, 0, 0);
    for (std::size_t v = 0; v < cage.vertexCount(); ++v) {
      sum += refined.at(v, i);
      minimum = std::min(minimum, refined.at(v, i));
      x = x + refined.at(v, i) * cage.vertices[v];
    }
    unity = std::max(unity, std::fabs(sum - 1.0));
    linear = std::max(linear, norm(x - refined.position(i)) / cage.diagonal);
  }
  EXPECT_LE(unity, 1e-6);
  EXPECT_GE(minimum, -1e-7);
  EXPECT_LE(linear, 1e-5);
}

// A 2-degree wedge: its clipped cells reach far beyond the last inside sample, where the reach
// pass extrapolates from two early samples per line (bounded by construction: error x (2m + 1),
// no compounding). Checks the values it gives: sum w = 1 and within a few units everywhere.
// (A smooth front like this one does not show the compounding of chained averages: 32 chained
// passes gave [-0.91, 1.89] here too; the reach pass is the design that cannot compound.)
TEST(HarmonicBake, ThinWedgeBandStaysBounded) {
  const double t = std::tan(M_PI / 180.0);  // half-angle 1 degree
  TriangleMesh mesh;
  mesh.points = {{0, 0, 0}, {1, -t, 0}, {1, t, 0}, {0, 0, 0.5}, {1, -t, 0.5}, {1, t, 0.5}};
  mesh.triangles = {{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {2, 0, 3}, {2, 3, 5}};
  const Cage cage = cageOf(mesh);
  const Baked b = bakeOf(cage, 64);
  EXPECT_EQ(b.bake.stats.unresolvedBand, 0);
  double lo = 0.0, hi = 0.0, unity = 0.0;
  for (std::size_t i = 0; i < b.count(); ++i) {
    double sum = 0.0;
    for (std::size_t v = 0; v < cage.vertexCount(); ++v) {
      lo = std::min(lo, b.at(v, i));
      hi = std::max(hi, b.at(v, i));
      sum += b.at(v, i);
    }
    unity = std::max(unity, std::fabs(sum - 1.0));
  }
  EXPECT_LE(unity, 1e-6);
  EXPECT_GE(lo, -4.0);
  EXPECT_LE(hi, 5.0);
  std::printf("2-degree wedge @64: band values in [%.3g, %.3g], max |sum w - 1| %.2e\n", lo, hi, unity);
}

// methods.md section 1: 0 <= w <= 1, sum w = 1 and sum w v = x at every interior sample, to
// solver tolerance (the bake's a-posteriori figures agree); band samples extrapolate linearly,
// so they keep sum w = 1 and linear precision up to the solver error times 1/theta.
TEST(HarmonicBake, DefiningPropertiesAtEverySampleOnEveryCage) {
  for (const auto& named : allCages()) {
    const Cage& cage = named.cage;
    const Baked b = bakeOf(cage, 28);
    double unity = 0, linear = 0, minW = 1, maxW = 0, bandUnity = 0, bandLinear = 0;
    for (std::size_t i = 0; i < b.count(); ++i) {
      double s = 0;
      Vec3 x;
      for (std::size_t v = 0; v < cage.vertexCount(); ++v) {
        const double w = b.at(v, i);
        s += w;
        x += w * cage.vertices[v];
        if (b.interior(i)) minW = std::min(minW, w), maxW = std::max(maxW, w);
      }
      const double e = norm(x - b.position(i)) / cage.diagonal;
      if (b.interior(i)) {
        unity = std::max(unity, std::fabs(s - 1));
        linear = std::max(linear, e);
      } else {
        bandUnity = std::max(bandUnity, std::fabs(s - 1));
        const auto& recipe = b.bake.valued.recipes[std::size_t(b.bake.valued.source[i])];
        if (recipe.kind != harmonic::ValuedSamples::RecipeKind::Mean) bandLinear = std::max(bandLinear, e);
      }
    }
    EXPECT_LE(unity, 1e-6) << named.name;
    EXPECT_GE(minW, -1e-7) << named.name;
    EXPECT_LE(maxW, 1 + 1e-7) << named.name;
    EXPECT_LE(linear, 1e-5) << named.name;
    EXPECT_LE(bandUnity, 1e-6) << named.name;
    EXPECT_LE(bandLinear, 1e-4) << named.name;
    EXPECT_NEAR(b.bake.stats.maxUnityError, unity, 1e-12) << named.name;
    EXPECT_TRUE(std::all_of(b.w.begin(), b.w.end(), [](double w) { return std::isfinite(w); })) << named.name;
    EXPECT_EQ(b.bake.stats.unresolvedBand, 0) << named.name;
    // Only sub-voxel features need the neighbour mean (the comb's 0.004-wide tooth).
    if (named.name.find("thin_comb") == std::string::npos) {
      EXPECT_EQ(b.bake.stats.averagedBand, 0) << named.name;
    }
    std::printf("%-24s averaged %4lld unknowns %7lld band %6lld iters %2d  unity %.1e  linear %.1e  min %.1e  band: unity %.1e linear %.1e\n",
                named.name.c_str(), (long long)b.bake.stats.averagedBand, (long long)b.bake.stats.unknowns, (long long)b.bake.stats.bandSamples,
                b.bake.stats.maxIterations, unity, linear, minW, bandUnity, bandLinear);
  }
}

// Second order: on the unit cube (convex, no re-entrant edges) the weights at fixed points at
// least 0.15 from the faces change 4x less per halving of h (first order would give 2x).
TEST(HarmonicBake, CubeWeightsConvergeAtSecondOrder) {
  const Cage cage = cageOf(testing::cubeMesh());
  std::vector<Vec3> points;
  for (const Vec3& p : testing::samplePoints(cage, 400, true, 0.0, 3))
    if (std::min({p.x, p.y, p.z, 1 - p.x, 1 - p.y, 1 - p.z}) >= 0.15) points.push_back(p);
  ASSERT_GE(points.size(), 50u);
  std::vector<std::vector<double>> values;
  std::vector<int> iterations;
  for (int resolution : {16, 32, 64}) {
    const Baked b = bakeOf(cage, resolution);
    iterations.push_back(b.bake.stats.maxIterations);
    std::vector<double> all, w;
    for (const Vec3& p : points) {
      ASSERT_TRUE(b.sample(p, w));
      all.insert(all.end(), w.begin(), w.end());
    }
    values.push_back(all);
  }
  double d1 = 0, d2 = 0;
  for (std::size_t k = 0; k < values[0].size(); ++k) {
    d1 = std::max(d1, std::fabs(values[1][k] - values[0][k]));
    d2 = std::max(d2, std::fabs(values[2][k] - values[1][k]));
  }
  std::printf("cube: max change 16->32 %.3e, 32->64 %.3e, ratio %.2f; iterations %d %d %d\n", d1, d2, d1 / d2,
              iterations[0], iterations[1], iterations[2]);
  EXPECT_GE(d1 / d2, 3.0);
  EXPECT_LE(d2, 2e-3);
}

// Multigrid: iteration counts stay roughly flat as the grid is refined 4x.
TEST(HarmonicBake, IterationCountsStayFlatUnderRefinement) {
  const Cage cage = cageOf(testing::blobMesh(5));
  std::vector<int> iterations;
  for (int resolution : {16, 32, 64}) iterations.push_back(bakeOf(cage, resolution).bake.stats.maxIterations);
  std::printf("blob: iterations %d %d %d\n", iterations[0], iterations[1], iterations[2]);
  EXPECT_LE(iterations[2], iterations[0] + 8);
  EXPECT_LE(iterations[2], 30);
}

TEST(HarmonicBake, UnreferencedVertexGetsZeroWeights) {
  TriangleMesh mesh = testing::cubeMesh();
  mesh.points.push_back({5, 5, 5});  // far away and in no triangle
  const Cage cage = cageOf(mesh);
  ASSERT_EQ(cage.unreferencedVertices.size(), 1u);
  const Baked b = bakeOf(cage, 20);
  const std::size_t extra = cage.vertexCount() - 1;
  for (std::size_t i = 0; i < b.count(); ++i) ASSERT_EQ(b.at(extra, i), 0.0);
  EXPECT_EQ(b.bake.vertexReports[extra].iterations, 0);
  EXPECT_TRUE(b.bake.vertexReports[extra].converged);
  EXPECT_LE(b.bake.stats.maxUnityError, 1e-6);
  // The grid is sized by the referenced vertices only.
  EXPECT_LT(b.bake.domain.dims[0], 40);
}

TEST(HarmonicBake, BitwiseIdenticalForAnyThreadCount) {
  const Cage cage = cageOf(testing::blobMesh(2));
  Baked one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = bakeOf(cage, 30);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = bakeOf(cage, 30);
  }
  ASSERT_EQ(one.w.size(), two.w.size());
  EXPECT_EQ(0, std::memcmp(one.w.data(), two.w.data(), one.w.size() * sizeof(double)));
}

// Blocks of any width (compiled 16/8/4/1, a padded 3) give the same bits: each lane's
// arithmetic is its own, so the memory fallback (widestBlockWithin) cannot change a bake.
TEST(HarmonicBake, BlockWidthDoesNotChangeTheWeights) {
  const Cage cage = cageOf(testing::blobMesh(4));
  ASSERT_GT(cage.vertexCount(), 16u);
  HarmonicBakeOptions o;
  const Baked reference = bakeOf(cage, 24, o);
  for (int lanes : {32, 8, 4, 3, 1}) {
    o.blockLanes = lanes;
    const Baked b = bakeOf(cage, 24, o);
    ASSERT_EQ(b.w.size(), reference.w.size());
    EXPECT_EQ(0, std::memcmp(b.w.data(), reference.w.data(), b.w.size() * sizeof(double))) << lanes << " lanes";
    for (std::size_t v = 0; v < cage.vertexCount(); ++v)
      EXPECT_EQ(b.bake.vertexReports[v].iterations, reference.bake.vertexReports[v].iterations) << v;
  }
}

TEST(HarmonicBake, WidestBlockWithinPicksTheWidestThatFits) {
  const Cage cage = cageOf(testing::blobMesh(4));
  const BakeDomain domain = makeBakeDomain(cage, 64, kDefaultMargin);
  HarmonicBakeOptions o;
  auto estimate = [&](int lanes) {
    HarmonicBakeOptions w = o;
    w.blockLanes = lanes;
    return double(estimateHarmonicBakeBytes(cage, domain, w));
  };
  const double extra = 1e6;
  ASSERT_LT(estimate(1), estimate(4));
  ASSERT_LT(estimate(8), estimate(16));
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, 1e15), 16);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, estimate(16) + extra), 16);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, estimate(16) + extra - 1), 8);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, estimate(4) + extra), 4);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, estimate(4) + extra - 1), 1);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, extra, estimate(1) + extra - 1), 0);
  // A requested width is rounded down to a compiled one (no padded block but the last), then
  // the narrower ones are tried.
  o.blockLanes = 12;
  EXPECT_EQ(harmonicBlockWidth(cage, o), 8);
  EXPECT_EQ(estimate(12), estimate(8));
  EXPECT_EQ(widestBlockWithin(cage, domain, o, 0, estimate(8)), 8);
  EXPECT_EQ(widestBlockWithin(cage, domain, o, 0, estimate(8) - 1), 4);
}

TEST(HarmonicBake, HighestResolutionWithinIsTheLastThatFits) {
  const Cage cage = cageOf(testing::blobMesh(4));
  HarmonicBakeOptions o;
  o.resolution = 400;
  auto least = [&](int resolution) {  // the narrowest plan's estimate at that resolution
    const BakeDomain d = makeBakeDomain(cage, resolution, o.margin);
    HarmonicBakeOptions w = o;
    w.blockLanes = 1;
    return double(estimateHarmonicBakeBytes(cage, d, w)) + double(estimateBakeGridBytes(cage, d)) +
           double(estimateBakeTableBytes(cage, d));  // the table section written beside the grids
  };
  const double limit = least(150);
  const int r = highestResolutionWithin(cage, o, limit);
  EXPECT_GE(r, 150);
  EXPECT_LT(r, 400);
  EXPECT_LE(least(r), limit);
  EXPECT_GT(least(r + 1), limit);
  EXPECT_EQ(highestResolutionWithin(cage, o, 1e18), 400);
  EXPECT_EQ(highestResolutionWithin(cage, o, 1e3), 0);
}

TEST(HarmonicBake, MissedToleranceIsReported) {
  const Cage cage = cageOf(testing::blobMesh(3));
  HarmonicBakeOptions o;
  o.maxIterations = 2;
  const Baked b = bakeOf(cage, 20, o);
  const bool anyMissed = std::any_of(b.bake.vertexReports.begin(), b.bake.vertexReports.end(),
                                     [](const harmonic::LaneReport& r) { return !r.converged && r.residual > 1e-8; });
  EXPECT_TRUE(anyMissed);
}

// The band plan's contract whatever samples it cannot reach: samples sorted and unique, every
// interior sample kept, unresolved band samples dropped (size = interior + bandSamples), every
// band sample's source its recipe, and every recipe reading only interior samples or targets of
// earlier recipes (the order evaluate() relies on). Extra valued samples on a sparse lattice
// force the compaction path (isolated ones far from the cage stay unresolved).
TEST(ExteriorBand, UnresolvedSamplesAreDroppedAndRecipesRenumbered) {
  const Cage cage = cageOf(testing::lPrismMesh());
  const BakeDomain d = makeBakeDomain(cage, 24);
  const CageVoxelization vox = voxelizeCage(cage, d);
  const harmonic::LaplaceSystem sys = harmonic::buildLaplaceSystem(vox.system);
  std::vector<std::uint8_t> extra(std::size_t(d.sampleCount()), 0);
  for (std::size_t s = 0; s < extra.size(); s += 97) extra[s] = 1;
  const std::vector<harmonic::WallCut> walls = wallCuts(vox, cage);
  const harmonic::ValuedSamples v = harmonic::planValuedSamples(sys, vox.system.cuts, 1, &extra, &walls);
  ASSERT_GT(v.unresolvedBand, 0) << "the lattice no longer leaves samples unresolved: the test needs a sparser one";

  EXPECT_TRUE(std::is_sorted(v.samples.begin(), v.samples.end()));
  EXPECT_EQ(std::adjacent_find(v.samples.begin(), v.samples.end()), v.samples.end());
  std::int64_t interior = 0;
  for (std::int64_t s = 0; s < d.sampleCount(); ++s) interior += sys.classes[std::size_t(s)] != harmonic::SampleClass::Outside;
  EXPECT_EQ(std::int64_t(v.size()), interior + v.bandSamples);
  EXPECT_EQ(v.bandSamples, std::int64_t(v.recipes.size()));
  ASSERT_EQ(v.kind.size(), v.size());
  ASSERT_EQ(v.source.size(), v.size());

  // order[i]: -1 for an interior sample, else the index of the recipe that values it.
  std::vector<std::int64_t> order(v.size(), -2);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v.kind[i] != harmonic::ValuedKind::Band) order[i] = -1;
  for (std::size_t r = 0; r < v.recipes.size(); ++r) {
    const std::int32_t t = v.recipes[r].target;
    ASSERT_TRUE(t >= 0 && std::size_t(t) < v.size()) << "recipe " << r;
    EXPECT_EQ(v.kind[std::size_t(t)], harmonic::ValuedKind::Band);
    EXPECT_EQ(v.source[std::size_t(t)], std::int32_t(r));
    EXPECT_EQ(order[std::size_t(t)], -2) << "sample valued twice";
    order[std::size_t(t)] = std::int64_t(r);
  }
  EXPECT_EQ(std::count(order.begin(), order.end(), std::int64_t(-2)), 0) << "band samples without a recipe";
  const auto readsEarlier = [&](std::int32_t k, std::size_t r) {
    return k >= 0 && std::size_t(k) < v.size() && order[std::size_t(k)] < std::int64_t(r);
  };
  std::int64_t bad = 0;
  using Kind = harmonic::ValuedSamples::RecipeKind;
  for (std::size_t r = 0; r < v.recipes.size(); ++r) {
    const auto& rc = v.recipes[r];
    for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
      if (rc.kind == Kind::Ghost) {
        bad += !readsEarlier(v.ghostTerms[std::size_t(t)].inside, r);
      } else if (rc.kind == Kind::Plane) {
        const auto& p = v.planeTerms[std::size_t(t)];
        bad += !readsEarlier(p.a, r) || !readsEarlier(p.b, r) || !readsEarlier(p.c, r);
      } else if (rc.kind == Kind::Line || rc.kind == Kind::Mean) {
        const auto& l = v.lineTerms[std::size_t(t)];
        bad += !readsEarlier(l.near, r) || (rc.kind == Kind::Line ? !readsEarlier(l.far, r) : l.far != -1);
      }
    }
  }
  EXPECT_EQ(bad, 0);
}

}  // namespace
// A small cage far from the origin: the memory estimate (its volume) and the a-posteriori
// linear-precision figure are translation invariant. A 1e-3 tetrahedron at 1e4 was estimated at
// 52 GiB (v0 . (v1 x v2) terms of ~1e12 cancelling to ~1e-9) and refused; a cube at 1e6 reported
// max |sum w v - x| = 2e-3 x diagonal for weights exact to 1e-8.
TEST(HarmonicBake, FarFromTheOriginEstimatesAndChecksAsAtTheOrigin) {
  const double scale = 1e-3;
  HarmonicBakeOptions o;
  o.resolution = 24;
  const Cage here = cageOf(testing::transformed(testing::tetrahedronMesh(), scale, Vec3(0.3, 0.2, 0.1), Vec3(0, 0, 0)));
  const double estimateHere = double(estimateHarmonicBakeBytes(here, makeBakeDomain(here, o.resolution, o.margin), o));
  const HarmonicBake atOrigin = bakeHarmonic(here, o, [](int, const double*, const HarmonicBake&) {});
  for (double offset : {1e4, 1e6}) {
    const Cage far = cageOf(testing::transformed(testing::tetrahedronMesh(), scale, Vec3(0.3, 0.2, 0.1), Vec3(offset, -offset, offset)));
    const double estimateFar = double(estimateHarmonicBakeBytes(far, makeBakeDomain(far, o.resolution, o.margin), o));
    EXPECT_NEAR(estimateFar / estimateHere, 1.0, 0.01) << offset;
    const HarmonicBake b = bakeHarmonic(far, o, [](int, const double*, const HarmonicBake&) {});
    EXPECT_EQ(b.stats.unknowns, atOrigin.stats.unknowns) << offset;
    EXPECT_LE(b.stats.maxUnityError, 1e-8) << offset;
    // Rounding the vertices at 1e6 to doubles moves them by ~1e-10, 1e-7 of this cage.
    EXPECT_LE(b.stats.maxLinearError / far.diagonal, 1e-6) << offset;
  }
}

}  // namespace cagebake
