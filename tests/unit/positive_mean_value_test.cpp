// Positive mean value coordinates (bake/positive_mean_value.h): positivity, partition of unity,
// MVC where the whole cage is seen, interpolation on the cage, agreement with an independent
// brute-force quadrature of the visible-part integral, convergence in the sphere resolution.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "cagebake/bake/mean_value.h"
#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/grids/mesh_io.h"
#include "coordinate_checks.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::allCages;
constexpr double kUnity = 1e-12;  // the bar: a normalised sum of non-negative terms
constexpr double kPi = 3.14159265358979323846;

double rowL1(const double* a, const double* b, std::size_t n) {
  double s = 0.0;
  for (std::size_t j = 0; j < n; ++j) s += std::abs(a[j] - b[j]);
  return s;
}

// Non-convex cages the product was not tuned on: the seven held-out near-surface cages.
std::vector<std::pair<std::string, Cage>> heldOutCages() {
  std::vector<std::pair<std::string, Cage>> out;
  for (const char* name : {"blob_star", "comb_thin", "cross_prism", "l_prism_b", "notched_cube", "u_prism_b", "u_thin_base"})
    out.emplace_back(name, loadCage(std::string(CAGEBAKE_SURFACE_CAGES_DIR) + "/" + name + ".obj"));
  return out;
}

void expectPositiveAndUnity(const Cage& cage, const std::vector<Vec3>& points, const std::string& name) {
  const PositiveMeanValueCoordinates pmvc(cage);
  const PositiveMeanValueCoordinates::Result r = pmvc.evaluate(points);
  const std::size_t nv = cage.vertexCount();
  for (std::size_t p = 0; p < points.size(); ++p) {
    const double* l = r.lambda.data() + p * nv;
    ASSERT_TRUE(testing::allFinite(l, nv)) << name << " point " << p << " at " << points[p].x << " " << points[p].y << " " << points[p].z;
    EXPECT_LE(testing::unityError(l, nv), kUnity) << name << " point " << p;
    for (std::size_t j = 0; j < nv; ++j) ASSERT_GE(l[j], 0.0) << name << " point " << p << " vertex " << j;
  }
}

TEST(PositiveMeanValue, NonNegativeAndSumToOneOnEveryTestCage) {
  for (const auto& c : allCages()) {
    expectPositiveAndUnity(c.cage, testing::samplePoints(c.cage, 150, true, 0.0, 11), c.name + " inside");
    expectPositiveAndUnity(c.cage, testing::samplePoints(c.cage, 60, false, 0.0, 12), c.name + " outside");
  }
}

TEST(PositiveMeanValue, NonNegativeAndSumToOneOnHeldOutNonConvexCages) {
  for (const auto& [name, cage] : heldOutCages()) {
    expectPositiveAndUnity(cage, testing::samplePoints(cage, 150, true, 0.0, 13), name + " inside");
    // Near the surface (1e-3 .. 1e-9 of the diagonal) above and below every face.
    std::vector<Vec3> near;
    for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
      const Triangle& tri = cage.triangles[t];
      const Vec3 centre = (1.0 / 3.0) * (cage.vertices[tri[0]] + cage.vertices[tri[1]] + cage.vertices[tri[2]]);
      for (double d : {1e-3, 1e-6, 1e-9, -1e-9, -1e-3}) near.push_back(centre - d * cage.diagonal * cage.normals[t]);
    }
    expectPositiveAndUnity(cage, near, name + " near the surface");
  }
}

TEST(PositiveMeanValue, EqualsMeanValueWhereTheWholeCageIsSeen) {
  // Inside a convex cage (and in the kernel of a star-shaped one) nothing is hidden: the
  // integral is MVC's, computed face by face in closed form (no sampling), so to rounding.
  for (const auto& c : allCages()) {
    if (!c.convex) continue;
    const auto points = testing::samplePoints(c.cage, 100, true, 1e-3, 21);
    const std::vector<double> mvc = MeanValueCoordinates(c.cage).evaluate(points);
    const auto r = PositiveMeanValueCoordinates(c.cage).evaluate(points);
    EXPECT_EQ(r.rays, 0u) << c.name;  // no contour from inside a convex cage: no rays either
    const std::size_t nv = c.cage.vertexCount();
    for (std::size_t p = 0; p < points.size(); ++p)
      EXPECT_LE(rowL1(r.lambda.data() + p * nv, mvc.data() + p * nv, nv), 1e-12) << c.name;
  }
  // The star-shaped held-out blob near its centre (its kernel holds the origin's neighbourhood).
  const Cage blob = loadCage(std::string(CAGEBAKE_SURFACE_CAGES_DIR) + "/blob_star.obj");
  const Vec3 centre = 0.5 * (blob.boundsMin + blob.boundsMax);
  std::vector<Vec3> points;
  for (int k = 0; k < 20; ++k)
    points.push_back(centre + 0.01 * blob.diagonal * Vec3{std::sin(1.0 + k), std::cos(2.0 * k), std::sin(0.3 * k)});
  const std::vector<double> mvc = MeanValueCoordinates(blob).evaluate(points);
  const PositiveMeanValueCoordinates pmvc(blob);
  PositiveMeanValueCoordinates::Workspace ws(blob);
  std::vector<double> l(blob.vertexCount());
  for (std::size_t p = 0; p < points.size(); ++p) {
    PositiveMeanValueCoordinates::PointReport report;
    pmvc.evaluate(points[p], l.data(), ws, &report);
    EXPECT_LE(rowL1(l.data(), mvc.data() + p * blob.vertexCount(), blob.vertexCount()), 1e-12) << "point " << p;
    EXPECT_EQ(report.errorBound, 0.0);
  }
}

TEST(PositiveMeanValue, InterpolatesOnTheCage) {
  // Points on a face get its barycentric hat weights; points 1e-8 of the diagonal inside stay
  // within 1e-5 of them (the face covers a hemisphere and 1/|p - x| concentrates on its foot).
  for (const auto& [name, cage] : heldOutCages()) {
    const PositiveMeanValueCoordinates pmvc(cage);
    PositiveMeanValueCoordinates::Workspace ws(cage);
    const std::size_t nv = cage.vertexCount();
    std::vector<double> l(nv), hat(nv);
    for (std::size_t t = 0; t < cage.triangleCount(); t += 3) {
      const Triangle& tri = cage.triangles[t];
      const Vec3 b{0.2, 0.3, 0.5};
      const Vec3 x = b.x * cage.vertices[tri[0]] + b.y * cage.vertices[tri[1]] + b.z * cage.vertices[tri[2]];
      std::fill(hat.begin(), hat.end(), 0.0);
      hat[tri[0]] = b.x, hat[tri[1]] = b.y, hat[tri[2]] = b.z;
      pmvc.evaluate(x, l.data(), ws);
      EXPECT_LE(rowL1(l.data(), hat.data(), nv), 1e-12) << name << " face " << t;
      pmvc.evaluate(x - 1e-8 * cage.diagonal * cage.normals[t], l.data(), ws);
      EXPECT_LE(rowL1(l.data(), hat.data(), nv), 1e-5) << name << " face " << t << " (1e-8 inside)";
    }
  }
}

// Independent quadrature of W_i = integral of phi_i(first hit) / distance over the sphere:
// brute-force double-precision ray casting against every triangle along M Fibonacci-sphere
// directions (no Embree, no contour, no clipping).
std::vector<double> bruteForce(const Cage& cage, const Vec3& x, int directions) {
  std::vector<double> w(cage.vertexCount(), 0.0);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / directions, r = std::sqrt(1.0 - z * z);
    const Vec3 d{r * std::cos(golden * i), r * std::sin(golden * i), z};
    double best = 1e300, bu = 0.0, bv = 0.0;
    int bestT = -1;
    for (std::size_t t = 0; t < cage.triangleCount(); ++t) {  // Moller-Trumbore
      const Triangle& tri = cage.triangles[t];
      const Vec3 e1 = cage.vertices[tri[1]] - cage.vertices[tri[0]], e2 = cage.vertices[tri[2]] - cage.vertices[tri[0]];
      const Vec3 p = cross(d, e2);
      const double det = dot(e1, p);
      if (det == 0.0) continue;
      const Vec3 s = x - cage.vertices[tri[0]];
      const double u = dot(s, p) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Vec3 q = cross(s, e1);
      const double v = dot(d, q) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double dist = dot(e2, q) / det;
      if (dist > 0.0 && dist < best) best = dist, bu = u, bv = v, bestT = int(t);
    }
    if (bestT < 0) continue;
    const Triangle& tri = cage.triangles[bestT];
    w[tri[0]] += (1.0 - bu - bv) / best;
    w[tri[1]] += bu / best;
    w[tri[2]] += bv / best;
  }
  double sum = 0.0;
  for (double v : w) sum += v;
  for (double& v : w) v /= sum;
  return w;
}

TEST(PositiveMeanValue, AgreesWithABruteForceQuadratureOfTheVisiblePart) {
  // The quadrature's own error, measured where the answer is known exactly (inside the cube
  // PMVC = MVC): with 200k directions it is below 2e-4 in L1 (discontinuous integrand: the
  // error shrinks like M^-3/4). On the non-convex cages the two must agree to that plus PMVC's
  // own a-posteriori bound.
  constexpr int kDirections = 200000;
  const Cage cube = makeCage(testing::cubeMesh(), "cube");
  const Vec3 c{0.31, 0.62, 0.44};
  std::vector<double> l(cube.vertexCount());
  MeanValueCoordinates::Workspace mws(cube);
  MeanValueCoordinates(cube).evaluate(c, l.data(), mws);
  const double quadratureError = rowL1(bruteForce(cube, c, kDirections).data(), l.data(), l.size());
  EXPECT_LE(quadratureError, 2e-4);
  for (const auto& [name, cage] : heldOutCages()) {
    if (name == "blob_star") continue;  // 320 faces: slow for a brute force
    const PositiveMeanValueCoordinates pmvc(cage);
    PositiveMeanValueCoordinates::Workspace ws(cage);
    std::vector<double> w(cage.vertexCount());
    for (const Vec3& x : testing::samplePoints(cage, 3, true, 0.02, 31)) {
      PositiveMeanValueCoordinates::PointReport report;
      pmvc.evaluate(x, w.data(), ws, &report);
      const std::vector<double> reference = bruteForce(cage, x, kDirections);
      EXPECT_LE(rowL1(w.data(), reference.data(), w.size()), 2e-4 + report.errorBound) << name;
    }
  }
}

TEST(PositiveMeanValue, ConvergesAsTheSphereResolutionIsRefined) {
  // The Ogre (every 131st model point): its bumpy cage leaves pieces cut by more than four arcs,
  // decided by one ray at the finest level. Against a fine resolution (2^22) the error never
  // exceeds the a-posteriori bound, and the worst error shrinks as the resolution grows.
  const std::string data = CAGEBAKE_SHARED_DATA "/qmvc/";
  const Cage cage = loadCage(data + "Ogre_Cage.obj");
  const std::vector<Vec3> all = readMesh(data + "Ogre.obj").points;
  std::vector<Vec3> points;
  for (std::size_t p = 0; p < all.size(); p += 131) points.push_back(all[p]);
  const std::size_t nv = cage.vertexCount();
  const auto reference = PositiveMeanValueCoordinates(cage, 1u << 22).evaluate(points);
  std::vector<double> worst;
  for (std::uint32_t samples : {256u, 4096u, 65536u}) {
    const PositiveMeanValueCoordinates pmvc(cage, samples);
    PositiveMeanValueCoordinates::Workspace ws(cage);
    std::vector<double> l(nv);
    double w = 0.0;
    for (std::size_t p = 0; p < points.size(); ++p) {
      PositiveMeanValueCoordinates::PointReport report;
      pmvc.evaluate(points[p], l.data(), ws, &report);
      const double error = rowL1(l.data(), reference.lambda.data() + p * nv, nv);
      EXPECT_LE(error, report.errorBound + 1e-12) << samples << " point " << p;
      w = std::max(w, error);
    }
    worst.push_back(w);
  }
  EXPECT_GT(worst[0], 0.0);  // the case is not trivial
  EXPECT_LT(worst[1], worst[0]);
  EXPECT_LT(worst[2], worst[1]);
  std::printf("worst L1 error at 256 / 4096 / 65536 samples: %.3g / %.3g / %.3g\n", worst[0], worst[1], worst[2]);
}

// Inside a closed cage exact PMVC reproduce x, so |sum lambda_i v_i - x| / max_i |v_i - x| is a
// lower bound on |lambda - lambda_exact|_1 and may not exceed the reported bound. Before the
// corner respreading of ill-conditioned pieces (pmvc_visible_part.cpp addTriangle), 17 Ogre
// points broke this (a sliver cell's corners of +-9.5e-3 clamped to one +9.5e-3: point 11110's
// linear error 2.6e-3 against a bound of 1.7e-4); they are checked here with every 97th point.
TEST(PositiveMeanValue, LinearPrecisionInsideStaysWithinTheBound) {
  const std::string data = CAGEBAKE_SHARED_DATA "/qmvc/";
  const Cage cage = loadCage(data + "Ogre_Cage.obj");
  const std::vector<Vec3> all = readMesh(data + "Ogre.obj").points;
  std::vector<std::size_t> ids = {4983,  7241,  9627,  11110, 13183, 16387, 16390, 16436, 21259,
                                  21443, 21467, 21475, 24138, 24174, 25030, 25261, 25852};
  for (std::size_t p = 0; p < all.size(); p += 97) ids.push_back(p);
  const PositiveMeanValueCoordinates pmvc(cage);
  PositiveMeanValueCoordinates::Workspace ws(cage);
  const std::size_t nv = cage.vertexCount();
  std::vector<double> l(nv);
  std::size_t inside = 0;
  double worst = 0.0;
  for (std::size_t p : ids) {
    PositiveMeanValueCoordinates::PointReport report;
    pmvc.evaluate(all[p], l.data(), ws, &report);
    if (!report.inside) continue;
    ++inside;
    Vec3 s{};
    double reach = 0.0;
    for (std::size_t j = 0; j < nv; ++j) {
      s = s + l[j] * cage.vertices[j];
      reach = std::max(reach, norm(cage.vertices[j] - all[p]));
    }
    const double linear = norm(s - all[p]) / reach;
    // 1e-12: the rounding of a sum of 118 weighted vertices (measured ~1e-15 where exact).
    EXPECT_LE(linear, report.errorBound + 1e-12) << "point " << p;
    worst = std::max(worst, linear);
  }
  EXPECT_GT(inside, 250u);
  std::printf("%zu inside points, worst linear error / reach %.3g\n", inside, worst);
}

TEST(PositiveMeanValue, SameBitsForAnyThreadCount) {
  const Cage cage = makeCage(testing::thinCombMesh(), "comb");
  const auto points = testing::samplePoints(cage, 300, true, 0.0, 51);
  std::vector<double> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = PositiveMeanValueCoordinates(cage).evaluate(points).lambda;
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = PositiveMeanValueCoordinates(cage).evaluate(points).lambda;
  }
  EXPECT_EQ(one, two);
}

// Embree's "threads=N" device config installs a process-wide tbb::global_control; "threads=1"
// once made every PMVC evaluation run on one core whatever --threads said.
TEST(PositiveMeanValue, LeavesTheProcessThreadLimitAlone) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  const Cage cage = makeCage(testing::thinCombMesh(), "comb");
  const PositiveMeanValueCoordinates pmvc(cage);
  EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), 2u);
}

TEST(PositiveMeanValue, RefusesAResolutionOutOfRange) {
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  EXPECT_THROW(PositiveMeanValueCoordinates(cage, PositiveMeanValueCoordinates::kMinSamples - 1), std::invalid_argument);
  EXPECT_THROW(PositiveMeanValueCoordinates(cage, PositiveMeanValueCoordinates::kMaxSamples + 1), std::invalid_argument);
}

}  // namespace
}  // namespace cagebake
