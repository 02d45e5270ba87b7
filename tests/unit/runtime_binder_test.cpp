// Binding from a harmonic bake (runtime/binder.h): partition of unity and linear precision at
// points inside (near the surface too), stored values at voxel centres, rest pose, rebind
// identity, thread-count determinism, influence limits and the outside policies.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "cagebake/grids/error.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/deformer.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::TestBake;
using testing::testBake;

struct BakeCase {
  const char* name;
  TriangleMesh mesh;
  int resolution;
};

// Small bakes of convex and non-convex cages (each bake takes well under a second).
std::vector<BakeCase> bakeCases() {
  return {{"cube", testing::cubeMesh(), 24},
          {"octahedron", testing::octahedronMesh(), 32},
          {"l_prism", testing::lPrismMesh(), 32},
          {"blob162", testing::blobMesh(3), 24}};
}

// Points inside the cage within `depth` of the surface: a random point of a random face,
// moved inwards by a random fraction of depth (at least 1e-6 of it).
std::vector<Vec3> nearSurfacePoints(const Cage& cage, std::size_t count, double depth, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> out;
  while (out.size() < count) {
    const Triangle& t = cage.triangles[std::size_t(rng() % cage.triangleCount())];
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Vec3& v0 = cage.vertices[t[0]];
    const Vec3 p = v0 + a * (cage.vertices[t[1]] - v0) + b * (cage.vertices[t[2]] - v0);
    const Vec3 n = triangleNormal(cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]]);
    const Vec3 x = p - (depth * std::max(1e-6, u(rng))) * n;
    if (testing::windingNumber(cage, x) > 0.5 && testing::distanceToSurface(cage, x) > 1e-9 * cage.diagonal)
      out.push_back(x);
  }
  return out;
}

struct RowStats {
  double maxUnity = 0.0, maxLinearDeep = 0.0, maxLinearNear = 0.0;
  std::size_t deep = 0, near = 0;
};

RowStats rowStats(const Cage& cage, double voxel, const std::vector<Vec3>& points, const SparseRows& w) {
  RowStats r;
  for (std::size_t p = 0; p < points.size(); ++p) {
    double sum = 0.0;
    Vec3 x;
    for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) {
      EXPECT_TRUE(std::isfinite(w.values[k]));
      sum += w.values[k];
      x += w.values[k] * cage.vertices[w.columns[k]];
    }
    r.maxUnity = std::max(r.maxUnity, std::fabs(sum - 1.0));
    const double e = norm(x - points[p]) / cage.diagonal;
    if (testing::distanceToSurface(cage, points[p]) > voxel) {
      r.maxLinearDeep = std::max(r.maxLinearDeep, e);
      ++r.deep;
    } else {
      r.maxLinearNear = std::max(r.maxLinearNear, e);
      ++r.near;
    }
  }
  return r;
}

TEST(RuntimeBinder, PartitionOfUnityAndLinearPrecisionInside) {
  for (const BakeCase& c : bakeCases()) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const double h = b.file.layout().voxelSize;
    std::vector<Vec3> points = testing::samplePoints(b.cage, 400, true, 0.0, 3);
    const auto near = nearSurfacePoints(b.cage, 400, h, 4);
    points.insert(points.end(), near.begin(), near.end());
    HarmonicBindOptions options;
    options.outside = OutsidePolicy::Error;  // every point is inside: none may be refused
    HarmonicBindReport report;
    const HarmonicBinding bound = bindHarmonicPoints(b.file, points, options, &report);
    EXPECT_EQ(report.outside, 0u) << c.name;
    EXPECT_GT(report.exactTests, 0u) << c.name;
    const RowStats r = rowStats(b.cage, h, points, bound.weights);
    EXPECT_GT(r.near, 300u) << c.name;
    EXPECT_GT(r.deep, 100u) << c.name;
    EXPECT_LE(r.maxUnity, 1e-6) << c.name;
    EXPECT_LE(r.maxLinearDeep, 1e-5) << c.name;
    EXPECT_LE(r.maxLinearNear, 1e-4) << c.name;
    std::printf("[ figures  ] %s at %d: max |sum w - 1| %.2e, linear error / diagonal %.2e (> 1 voxel from the "
                "surface), %.2e (within 1 voxel)\n",
                c.name, c.resolution, r.maxUnity, r.maxLinearDeep, r.maxLinearNear);
  }
}

TEST(RuntimeBinder, InsideTestAgreesWithTheWindingNumber) {
  auto cases = bakeCases();
  cases.push_back({"thin_comb", testing::thinCombMesh(), 24});  // a tooth far thinner than a voxel
  for (const BakeCase& c : cases) {
    const TestBake& b = testBake(c.name, c.mesh, c.resolution);
    const double h = b.file.layout().voxelSize;
    auto points = testing::samplePoints(b.cage, 1500, true, 0.0, 8, 0.3);
    const auto outside = testing::samplePoints(b.cage, 1500, false, 0.0, 9, 0.3);
    points.insert(points.end(), outside.begin(), outside.end());
    // Near the surface on both sides.
    const auto nearIn = nearSurfacePoints(b.cage, 500, 2.5 * h, 10);
    points.insert(points.end(), nearIn.begin(), nearIn.end());
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> jitter(-2.5 * h, 2.5 * h);
    for (const Vec3& x : nearIn) points.push_back(x + Vec3{jitter(rng), jitter(rng), jitter(rng)});
    std::size_t checked = 0;
    for (const Vec3& x : points) {
      if (testing::distanceToSurface(b.cage, x) < 1e-9 * b.cage.diagonal) continue;
      ++checked;
      ASSERT_EQ(insideBakeCage(b.file, x), testing::windingNumber(b.cage, x) > 0.5)
          << c.name << " at " << x.x << " " << x.y << " " << x.z << " sdf " << bakeSignedDistance(b.file.samples(), x);
    }
    EXPECT_GE(checked, 4000u);
  }
}

TEST(RuntimeBinder, VoxelCentresGiveTheStoredValues) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  const BakeSamples& s = b.file.samples();
  const std::size_t V = b.cage.vertexCount();
  std::vector<double> a(V);
  std::vector<Vec3> centres;
  std::vector<std::int64_t> rows;
  for (std::size_t r = 0; r < s.rows(); r += 7) {
    const auto c = s.coordinates(std::int64_t(r));
    const BakeGridLayout& L = s.layout;
    const Vec3 x = L.origin + L.voxelSize * Vec3{double(c[0]), double(c[1]), double(c[2])};
    // (x - origin) / h may be off the integer by an ulp: a neighbour then weighs ~1e-16.
    const double present = sampleBakeWeights(s, x, a.data());
    EXPECT_NEAR(present, 1.0, 1e-12);
    for (std::size_t v = 0; v < V; ++v) ASSERT_NEAR(a[v], double(s.weights(std::int64_t(r))[v]), 1e-12) << r;
    // Bound weights are the stored ones only at least delta (2 voxels) deep; nearer the cage
    // they are blended towards the hat values (runtime_surface_test.cpp).
    if (s.rowInside[r] && testing::distanceToSurface(b.cage, x) > 2.0 * L.voxelSize * (1 + 1e-9)) {
      centres.push_back(x);
      rows.push_back(std::int64_t(r));
    }
  }
  // Bound at inside centres without dropping anything: the stored values over their sum.
  HarmonicBindOptions options;
  options.threshold = 0.0;
  const HarmonicBinding bound = bindHarmonicPoints(b.file, centres, options);
  EXPECT_GT(centres.size(), 100u);
  for (std::size_t p = 0; p < centres.size(); ++p) {
    const float* w = s.weights(rows[p]);
    double sum = 0.0;
    for (std::size_t v = 0; v < V; ++v) sum += w[v];
    std::vector<double> dense(V, 0.0);
    for (auto k = bound.weights.offsets[p]; k < bound.weights.offsets[p + 1]; ++k) dense[bound.weights.columns[k]] = bound.weights.values[k];
    for (std::size_t v = 0; v < V; ++v) ASSERT_NEAR(dense[v], double(w[v]) / sum, 1e-12);
  }
}

TEST(RuntimeBinder, RestPoseReproducesTheModelExactlyAndAffinePosesAreFollowed) {
  const TestBake& b = testBake("blob162", testing::blobMesh(3), 24);
  PolygonMesh model;
  model.points = testing::samplePoints(b.cage, 500, true, 0.0, 13);
  const auto near = nearSurfacePoints(b.cage, 200, b.file.layout().voxelSize, 14);
  model.points.insert(model.points.end(), near.begin(), near.end());
  const auto outside = testing::samplePoints(b.cage, 50, false, 0.0, 15, 0.1);
  model.points.insert(model.points.end(), outside.begin(), outside.end());
  for (int maxInfluences : {0, 8}) {
    HarmonicBindOptions options;
    options.maxInfluences = maxInfluences;
    const BoundWeights w = bindHarmonic(b.file, model, options);
    EXPECT_EQ(w.method, WeightMethod::Harmonic);
    EXPECT_EQ(w.cageFingerprint, cageFingerprint(b.cage));
    std::vector<Vec3> out;
    Deformer(w).deform(b.cage.vertices, out);
    for (std::size_t p = 0; p < out.size(); ++p) ASSERT_EQ(out[p], model.points[p]) << p;  // displacement form
    if (maxInfluences) continue;
    // An affine pose moves inside points affinely (to linear precision).
    auto affine = [](const Vec3& v) { return Vec3{1.5 * v.x + 0.2 * v.y, v.y - 0.3 * v.z, 0.7 * v.z + 0.1 * v.x} + Vec3{3, -1, 2}; };
    std::vector<Vec3> posed;
    for (const Vec3& v : b.cage.vertices) posed.push_back(affine(v));
    Deformer(w).deform(posed, out);
    for (std::size_t p = 0; p < out.size(); ++p)
      if (!(w.pointFlags[p] & kPointExtended)) {
        EXPECT_LE(norm(out[p] - affine(model.points[p])), 2e-4 * b.cage.diagonal) << p;
      }
  }
}

TEST(RuntimeBinder, WeightsFileRoundTripAndChecks) {
  const TestBake& b = testBake("cube", testing::cubeMesh(), 24);
  PolygonMesh model;
  model.points = testing::samplePoints(b.cage, 200, true, 0.0, 16);
  const BoundWeights w = bindHarmonic(b.file, model, HarmonicBindOptions{});
  const std::string path = testing::testTempDir() + "/harmonic.cbw";
  writeWeightsFile(path, w);
  const BoundWeights r = readWeightsFile(path);
  EXPECT_EQ(r.method, WeightMethod::Harmonic);
  EXPECT_EQ(r.vertexWeights.values, w.vertexWeights.values);
  EXPECT_EQ(r.vertexWeights.columns, w.vertexWeights.columns);
  EXPECT_EQ(r.vertexWeights.offsets, w.vertexWeights.offsets);
  const WeightChecks checks = checkWeights(r);
  EXPECT_LE(checks.maxUnityError, 1e-12);
  EXPECT_LE(checks.maxLinearError, 1e-4);
  EXPECT_EQ(checks.nonFinite, 0u);
}

bool sameRow(const SparseRows& a, std::size_t pa, const SparseRows& b, std::size_t pb) {
  const auto na = a.offsets[pa + 1] - a.offsets[pa], nb = b.offsets[pb + 1] - b.offsets[pb];
  if (na != nb) return false;
  return std::memcmp(a.columns.data() + a.offsets[pa], b.columns.data() + b.offsets[pb], na * sizeof(std::uint32_t)) == 0 &&
         std::memcmp(a.values.data() + a.offsets[pa], b.values.data() + b.offsets[pb], na * sizeof(double)) == 0;
}

TEST(RuntimeBinder, RebindGivesUnchangedPointsBitwiseIdenticalWeights) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  std::vector<Vec3> model = testing::samplePoints(b.cage, 3000, true, 0.0, 17);
  const auto outside = testing::samplePoints(b.cage, 100, false, 0.0, 18, 0.1);
  model.insert(model.end(), outside.begin(), outside.end());
  HarmonicBindOptions options;
  options.maxInfluences = 6;
  const HarmonicBinding first = bindHarmonicPoints(b.file, model, options);
  // The edit: every 10th point moved, every 7th removed, new points added, order reversed.
  std::vector<Vec3> edited;
  std::vector<long> origin;  // index in `model`, -1 for new or moved points
  for (std::size_t p = model.size(); p-- > 0;) {
    if (p % 7 == 0) continue;
    if (p % 10 == 0) {
      edited.push_back(model[p] + Vec3{1e-3, -2e-3, 1e-3});
      origin.push_back(-1);
    } else {
      edited.push_back(model[p]);
      origin.push_back(long(p));
    }
    if (p % 13 == 0) {
      edited.push_back(0.5 * (model[p] + model[(p + 1) % model.size()]));
      origin.push_back(-1);
    }
  }
  const HarmonicBinding second = bindHarmonicPoints(b.file, edited, options);
  std::size_t same = 0;
  for (std::size_t q = 0; q < edited.size(); ++q) {
    if (origin[q] < 0) continue;
    ASSERT_TRUE(sameRow(first.weights, std::size_t(origin[q]), second.weights, q)) << "point " << origin[q];
    EXPECT_EQ(first.flags[std::size_t(origin[q])], second.flags[q]);
    ++same;
  }
  EXPECT_GT(same, 2000u);
}

TEST(RuntimeBinder, ResultDoesNotDependOnTheThreadCount) {
  const TestBake& b = testBake("blob162", testing::blobMesh(3), 24);
  std::vector<Vec3> model = testing::samplePoints(b.cage, 4000, true, 0.0, 19);
  const auto outside = testing::samplePoints(b.cage, 200, false, 0.0, 20, 0.2);
  model.insert(model.end(), outside.begin(), outside.end());
  for (int maxInfluences : {0, 12}) {
    HarmonicBindOptions options;
    options.maxInfluences = maxInfluences;
    HarmonicBinding one, two;
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
      one = bindHarmonicPoints(b.file, model, options);
    }
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
      two = bindHarmonicPoints(b.file, model, options);
    }
    EXPECT_EQ(one.weights.offsets, two.weights.offsets);
    EXPECT_EQ(one.weights.columns, two.weights.columns);
    ASSERT_EQ(one.weights.values.size(), two.weights.values.size());
    EXPECT_EQ(std::memcmp(one.weights.values.data(), two.weights.values.data(), one.weights.values.size() * sizeof(double)), 0);
    EXPECT_EQ(one.flags, two.flags);
    EXPECT_EQ(one.outsidePoints, two.outsidePoints);
  }
}

TEST(RuntimeBinder, MaxInfluencesKeepsTheLargestAndRenormalises) {
  const TestBake& b = testBake("blob162", testing::blobMesh(3), 24);
  const auto points = testing::samplePoints(b.cage, 300, true, 0.0, 21);
  HarmonicBindOptions all;
  all.threshold = 0.0;
  const HarmonicBinding full = bindHarmonicPoints(b.file, points, all);
  for (int k : {1, 4, 16}) {
    HarmonicBindOptions options;
    options.threshold = 0.0;
    options.maxInfluences = k;
    options.influenceChoice = InfluenceChoice::Largest;  // the old rule; the fit: influence_limit_test.cpp
    const HarmonicBinding cut = bindHarmonicPoints(b.file, points, options);
    for (std::size_t p = 0; p < points.size(); ++p) {
      const auto n = cut.weights.offsets[p + 1] - cut.weights.offsets[p];
      const auto nonZero = full.weights.offsets[p + 1] - full.weights.offsets[p];  // fewer near the surface
      ASSERT_EQ(n, std::min(nonZero, std::size_t(k)));
      double sum = 0.0, smallestKept = HUGE_VAL;
      for (auto q = cut.weights.offsets[p]; q < cut.weights.offsets[p + 1]; ++q) {
        sum += cut.weights.values[q];
        if (q > cut.weights.offsets[p]) {
          EXPECT_LT(cut.weights.columns[q - 1], cut.weights.columns[q]);
        }
        // the same column in the full row
        for (auto f = full.weights.offsets[p]; f < full.weights.offsets[p + 1]; ++f)
          if (full.weights.columns[f] == cut.weights.columns[q]) smallestKept = std::min(smallestKept, std::fabs(full.weights.values[f]));
      }
      EXPECT_NEAR(sum, 1.0, 1e-14);
      std::size_t larger = 0;  // full weights strictly larger than the smallest kept one
      for (auto f = full.weights.offsets[p]; f < full.weights.offsets[p + 1]; ++f)
        larger += std::fabs(full.weights.values[f]) > smallestKept;
      EXPECT_LT(larger, std::size_t(k));
    }
  }
}

TEST(RuntimeBinder, OutsidePolicies) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  std::vector<Vec3> points = testing::samplePoints(b.cage, 200, true, 0.0, 22);
  const auto outside = testing::samplePoints(b.cage, 100, false, 0.0, 23, 0.5);
  const std::size_t firstOutside = 37;
  points.insert(points.begin() + firstOutside, outside.begin(), outside.end());
  points.push_back({1e6, -1e6, 3e5});  // far away, off the grid
  std::vector<std::uint32_t> expected;
  for (std::size_t p = 0; p < points.size(); ++p)
    if (testing::windingNumber(b.cage, points[p]) < 0.5) expected.push_back(std::uint32_t(p));
  ASSERT_EQ(expected.size(), outside.size() + 1);

  HarmonicBindOptions options;
  options.outside = OutsidePolicy::Error;
  options.pointsName = "model.xyz";
  try {
    bindHarmonicPoints(b.file, points, options);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataError);
    EXPECT_EQ(e.file(), "model.xyz");
    EXPECT_NE(std::string(e.what()).find("model point 37 "), std::string::npos) << e.what();
  }

  options.outside = OutsidePolicy::Defer;
  HarmonicBindReport report;
  const HarmonicBinding deferred = bindHarmonicPoints(b.file, points, options, &report);
  EXPECT_EQ(deferred.outsidePoints, expected);
  EXPECT_EQ(report.outside, expected.size());
  EXPECT_EQ(report.firstOutside, firstOutside);
  for (std::uint32_t p : expected) {
    EXPECT_EQ(deferred.weights.offsets[p + 1], deferred.weights.offsets[p]);
    EXPECT_EQ(deferred.flags[p], kPointExtended);
  }

  options.outside = OutsidePolicy::Nearest;
  options.threshold = 0.0;
  const HarmonicBinding nearest = bindHarmonicPoints(b.file, points, options);
  EXPECT_EQ(nearest.outsidePoints, expected);
  const BakeSamples& s = b.file.samples();
  const BakeGridLayout& L = s.layout;
  for (std::uint32_t p : expected) {
    // The stored weights (normalised) of the nearest inside sample.
    double best = HUGE_VAL;
    std::int64_t bestRow = -1;
    for (std::size_t r = 0; r < s.rows(); ++r) {
      if (!s.rowInside[r]) continue;
      const auto c = s.coordinates(std::int64_t(r));
      const double d = squaredNorm(L.origin + L.voxelSize * Vec3{double(c[0]), double(c[1]), double(c[2])} - points[p]);
      if (d < best) best = d, bestRow = std::int64_t(r);
    }
    const float* w = s.weights(bestRow);
    double sum = 0.0;
    for (std::size_t v = 0; v < b.cage.vertexCount(); ++v) sum += w[v];
    for (auto k = nearest.weights.offsets[p]; k < nearest.weights.offsets[p + 1]; ++k)
      EXPECT_NEAR(nearest.weights.values[k], w[nearest.weights.columns[k]] / sum, 1e-12) << p;
    EXPECT_EQ(nearest.flags[p], kPointExtended);
  }
  // Inside rows are the same whatever the policy.
  for (std::size_t p = 0; p < points.size(); ++p)
    if (!(deferred.flags[p] & kPointExtended)) {
      HarmonicBindOptions zero;
      zero.threshold = 0.0;
      zero.outside = OutsidePolicy::Defer;
      const HarmonicBinding again = bindHarmonicPoints(b.file, {points[p]}, zero);
      ASSERT_TRUE(sameRow(nearest.weights, p, again.weights, 0));
    }
}

TEST(RuntimeBinder, NonFinitePointIsRefused) {
  const TestBake& b = testBake("cube", testing::cubeMesh(), 24);
  std::vector<Vec3> points = {{0.5, 0.5, 0.5}, {NAN, 0.5, 0.5}};
  EXPECT_THROW(bindHarmonicPoints(b.file, points, HarmonicBindOptions{}), Error);
}

TEST(RuntimeBinder, SparsifyAndSplice) {
  const double dense[6] = {0.5, 1e-12, 0.25, -0.05, 0.3, 0.0};
  std::uint32_t scratch[6];
  SparseRows rows;
  appendSparsifiedRow(dense, 6, 1e-8, 0, rows, scratch);  // drops 1e-12 and the zero
  ASSERT_EQ(rows.nonZeros(), 4u);
  EXPECT_EQ(rows.columns, (std::vector<std::uint32_t>{0, 2, 3, 4}));
  EXPECT_DOUBLE_EQ(rows.values[0], 0.5 / 1.0);
  appendSparsifiedRow(dense, 6, 0.0, 2, rows, scratch);  // the two largest |w|: 0.5, 0.3
  EXPECT_EQ(rows.rows(), 2u);
  EXPECT_EQ(std::vector<std::uint32_t>(rows.columns.begin() + 4, rows.columns.end()), (std::vector<std::uint32_t>{0, 4}));
  EXPECT_DOUBLE_EQ(rows.values[4], 0.5 / 0.8);
  EXPECT_DOUBLE_EQ(rows.values[5], 0.3 / 0.8);

  SparseRows base, replacement;
  for (int p = 0; p < 4; ++p) {
    const double row[3] = {double(p), 1.0, 0.0};
    base.appendDense(row, 3);
  }
  const double r[3] = {0.0, 0.0, 7.0};
  replacement.appendDense(r, 3);
  const SparseRows spliced = spliceRows(base, {2}, replacement);
  EXPECT_EQ(spliced.offsets, (std::vector<std::uint64_t>{0, 1, 3, 4, 6}));
  EXPECT_EQ(spliced.columns, (std::vector<std::uint32_t>{1, 0, 1, 2, 0, 1}));
  EXPECT_EQ(spliced.values[3], 7.0);
}

}  // namespace
}  // namespace cagebake

namespace cagebake {
namespace {

// A comb whose tooth (0.004 wide) is far thinner than a voxel: points in the tooth have cells
// without inside corners; they are still inside (exact test) and get finite weights summing to 1.
TEST(RuntimeBinder, FeaturesThinnerThanAVoxel) {
  const TestBake& b = testBake("thin_comb", testing::thinCombMesh(), 24);
  std::vector<Vec3> points = testing::samplePoints(b.cage, 2000, true, 0.0, 30);
  const auto outside = testing::samplePoints(b.cage, 1000, false, 0.0, 31, 0.05);
  points.insert(points.end(), outside.begin(), outside.end());
  HarmonicBindOptions options;
  options.outside = OutsidePolicy::Defer;
  HarmonicBindReport report;
  const HarmonicBinding bound = bindHarmonicPoints(b.file, points, options, &report);
  std::size_t inside = 0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const bool expectInside = testing::windingNumber(b.cage, points[p]) > 0.5;
    ASSERT_EQ(!(bound.flags[p] & kPointExtended), expectInside) << p;
    if (!expectInside) continue;
    ++inside;
    double sum = 0.0;
    for (auto k = bound.weights.offsets[p]; k < bound.weights.offsets[p + 1]; ++k) {
      ASSERT_TRUE(std::isfinite(bound.weights.values[k]));
      sum += bound.weights.values[k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12) << p;
  }
  EXPECT_EQ(inside, 2000u);
  std::printf("[ figures  ] thin comb at 24: %zu exact tests, %zu near the surface, %zu with a corner without weights\n",
              report.exactTests, report.nearSurface, report.missingCorners);
}

}  // namespace
}  // namespace cagebake
