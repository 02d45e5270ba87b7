// Green coordinates: the properties of methods.md sections 3 and 4, the exterior extension
// and the near-surface band.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "cagebake/bake/green.h"
#include "cagebake/bake/green_lipman.h"
#include "cagebake/grids/weights.h"
#include "cagebake/runtime/deformer.h"
#include "coordinate_checks.h"
#include "quadrature.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::allCages;

constexpr double kUnity = 1e-12;
constexpr double kLinear = 1e-10;

struct Coordinates {
  std::vector<double> omega, psi;
  PointKind kind;
};

Coordinates evaluate(const GreenCoordinates& g, const Vec3& x) {
  GreenCoordinates::Workspace ws(g.cage());
  Coordinates c{std::vector<double>(g.cage().vertexCount()), std::vector<double>(g.cage().triangleCount()),
                PointKind::Inside};
  c.kind = g.evaluate(x, c.omega.data(), c.psi.data(), ws);
  return c;
}

void expectReproduces(const Cage& cage, const std::vector<Vec3>& points, const std::string& name,
                      double unity = kUnity) {
  GreenCoordinates g(cage);
  for (const Vec3& x : points) {
    const Coordinates c = evaluate(g, x);
    ASSERT_TRUE(testing::allFinite(c.omega.data(), c.omega.size()) && testing::allFinite(c.psi.data(), c.psi.size()))
        << name;
    EXPECT_LE(testing::unityError(c.omega.data(), c.omega.size()), unity) << name;
    EXPECT_LE(testing::linearError(cage, c.omega.data(), c.psi.data(), x), kLinear) << name;
  }
}

TEST(Green, BuiltFromATemporaryCageStaysValid) {
  // It keeps its own copy of the cage (a reference to a temporary would dangle: ASan catches it).
  const GreenCoordinates green(makeCage(testing::lPrismMesh(), "l"));
  const Cage cage = makeCage(testing::lPrismMesh(), "l");
  const auto points = testing::samplePoints(cage, 30, true, 0.0, 32);
  const GreenCoordinates::Result r = green.evaluate(points);
  for (std::size_t p = 0; p < points.size(); ++p)
    EXPECT_LE(testing::linearError(cage, r.omega.data() + p * cage.vertexCount(), r.psi.data() + p * cage.triangleCount(),
                                   points[p]),
              kLinear);
}

TEST(Green, PartitionOfUnityAndLinearPrecisionInside) {
  for (const auto& c : allCages()) expectReproduces(c.cage, testing::samplePoints(c.cage, 200, true, 0.0, 11), c.name);
}

TEST(Green, ExtendedCoordinatesReproduceOutsidePoints) {
  for (const auto& c : allCages()) {
    const auto points = testing::samplePoints(c.cage, 100, false, 1e-5, 12);
    GreenCoordinates g(c.cage);
    for (const Vec3& x : points) EXPECT_EQ(evaluate(g, x).kind, PointKind::Outside) << c.name;
    expectReproduces(c.cage, points, c.name);
  }
}

TEST(Green, OnAndNearTheSurface) {
  for (const auto& c : allCages()) {
    std::vector<Vec3> points;
    for (std::size_t t = 0; t < c.cage.triangleCount(); ++t) {
      const Triangle& tri = c.cage.triangles[t];
      const Vec3 &a = c.cage.vertices[tri[0]], &b = c.cage.vertices[tri[1]], &d = c.cage.vertices[tri[2]];
      const Vec3 centre = (1.0 / 3.0) * (a + b + d);
      for (double h : {1e-3, 1e-5, 1e-7, 0.0, -1e-7, -1e-5, -1e-3})
        points.push_back(centre - h * c.cage.diagonal * c.cage.normals[t]);
      points.push_back(0.5 * (a + b));  // on an edge
      points.push_back(a);              // on a vertex
    }
    // The comb's caps are ear-clipped into slivers of aspect ratio ~300: within 1e-5 of
    // them the face heights' rounding (eps times the sliver's length) shows in the solid
    // angles, and partition of unity reaches ~3e-12 (docs/coordinates.md). Linear
    // precision keeps the common bar.
    const bool slivers = c.name.rfind("thin_comb", 0) == 0;
    expectReproduces(c.cage, points, c.name, slivers ? 1e-11 : kUnity);
  }
}

TEST(Green, AgreesWithQuadratureOfTheDefinition) {
  for (const auto& c : allCages()) {
    if (c.cage.triangleCount() > 40) continue;
    GreenCoordinates g(c.cage);
    for (const Vec3& x : testing::samplePoints(c.cage, 3, true, 1e-3, 13)) {
      const Coordinates got = evaluate(g, x);
      const auto q = testing::greenByQuadrature(c.cage, x, 1e-11 / c.cage.diagonal);
      for (std::size_t i = 0; i < got.omega.size(); ++i) EXPECT_NEAR(got.omega[i], q[i], 1e-8) << c.name;
      // psi has units of length: compare relative to the diagonal.
      for (std::size_t t = 0; t < got.psi.size(); ++t)
        EXPECT_NEAR(got.psi[t] / c.cage.diagonal, q[got.omega.size() + t] / c.cage.diagonal, 1e-8) << c.name;
    }
  }
}

TEST(Green, AgreesWithLipmansOwnFormulas) {
  for (const auto& c : allCages()) {
    GreenCoordinates g(c.cage);
    std::vector<double> omega(c.cage.vertexCount()), psi(c.cage.triangleCount());
    for (const Vec3& x : testing::samplePoints(c.cage, 50, true, 1e-2, 14)) {
      const Coordinates got = evaluate(g, x);
      greenCoordinatesLipmanForm(c.cage, x, omega.data(), psi.data());
      for (std::size_t i = 0; i < omega.size(); ++i) EXPECT_NEAR(got.omega[i], omega[i], 1e-9) << c.name;
      for (std::size_t t = 0; t < psi.size(); ++t) EXPECT_NEAR(got.psi[t], psi[t], 1e-9 * c.cage.diagonal) << c.name;
    }
  }
}

TEST(Green, CubeCentreWhereAProjectionFallsOnADiagonal) {
  // The centre projects onto the diagonal edge of every face: lambda = 0 sub-triangles.
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  expectReproduces(cage, {{0.5, 0.5, 0.5}}, "cube centre");
  const Coordinates c = evaluate(GreenCoordinates(cage), {0.5, 0.5, 0.5});
  const auto q = testing::greenByQuadrature(cage, {0.5, 0.5, 0.5}, 1e-11);
  for (std::size_t i = 0; i < c.omega.size(); ++i) EXPECT_NEAR(c.omega[i], q[i], 1e-9);
}

BoundWeights bindAll(const Cage& cage, const std::vector<Vec3>& points) {
  const GreenCoordinates::Result r = GreenCoordinates(cage).evaluate(points);
  BoundWeights w;
  w.method = WeightMethod::Green;
  w.cageVertices = cage.vertices;
  w.cageTriangles = cage.triangles;
  w.model.points = points;
  for (std::size_t p = 0; p < points.size(); ++p) {
    w.vertexWeights.appendDense(r.omega.data() + p * cage.vertexCount(), cage.vertexCount());
    w.faceWeights.appendDense(r.psi.data() + p * cage.triangleCount(), cage.triangleCount());
  }
  w.pointFlags.assign(points.size(), 0);
  return w;
}

TEST(Green, SimilarityOfTheCageMovesTheModelBySameSimilarity) {
  for (const auto& c : allCages()) {
    auto points = testing::samplePoints(c.cage, 100, true, 0.0, 15);
    const auto outside = testing::samplePoints(c.cage, 30, false, 1e-5, 16);
    points.insert(points.end(), outside.begin(), outside.end());
    const BoundWeights w = bindAll(c.cage, points);
    const double scale = 2.5;
    const Vec3 angles{0.7, -0.2, 1.3}, shift{3.0, -1.0, 10.0};
    std::vector<Vec3> posed;
    for (const Vec3& v : c.cage.vertices) posed.push_back(testing::applyTransform(v, scale, angles, shift));
    std::vector<Vec3> out;
    Deformer(w).deform(posed, out);
    for (std::size_t p = 0; p < points.size(); ++p) {
      const Vec3 expected = testing::applyTransform(points[p], scale, angles, shift);
      EXPECT_LE(norm(out[p] - expected), 1e-9 * scale * c.cage.diagonal) << c.name << " point " << p;
    }
  }
}

TEST(Green, ExteriorExtensionIsContinuousAcrossAFace) {
  for (const auto& c : allCages()) {
    GreenCoordinates g(c.cage);
    // Posed cage: a non-rigid pose, so continuity of the deformation is a real test.
    std::vector<Vec3> posed = c.cage.vertices;
    for (std::size_t i = 0; i < posed.size(); ++i) posed[i] += (0.05 * c.cage.diagonal * ((i % 3) - 1.0)) * Vec3{1, 0.5, -0.3};
    for (std::size_t t = 0; t < c.cage.triangleCount(); ++t) {
      const Triangle& tri = c.cage.triangles[t];
      const Vec3 centre = (1.0 / 3.0) * (c.cage.vertices[tri[0]] + c.cage.vertices[tri[1]] + c.cage.vertices[tri[2]]);
      const double eps = 1e-5 * c.cage.diagonal;
      const Vec3 in = centre - eps * c.cage.normals[t], out = centre + eps * c.cage.normals[t];
      const BoundWeights w = bindAll(c.cage, {in, out});
      std::vector<Vec3> moved;
      Deformer(w).deform(posed, moved);
      // Across a gap of 2 eps the deformation moves by O(eps), not O(1).
      EXPECT_LE(norm((moved[1] - moved[0]) - (out - in)), 50.0 * eps) << c.name << " face " << t;
    }
  }
}

TEST(Green, RestPoseReproducesTheModel) {
  for (const auto& c : allCages()) {
    auto points = testing::samplePoints(c.cage, 50, true, 0.0, 17);
    const auto outside = testing::samplePoints(c.cage, 20, false, 0.0, 18);
    points.insert(points.end(), outside.begin(), outside.end());
    const BoundWeights w = bindAll(c.cage, points);
    std::vector<Vec3> out;
    Deformer(w).deform(c.cage.vertices, out);
    for (std::size_t p = 0; p < points.size(); ++p) EXPECT_LE(norm(out[p] - points[p]), 1e-10 * c.cage.diagonal);
  }
}

TEST(Green, SameResultForAnyThreadCount) {
  const Cage cage = makeCage(testing::icosphereMesh(2), "ico");
  const auto points = testing::samplePoints(cage, 1000, true, 0.0, 19);
  GreenCoordinates::Result one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = GreenCoordinates(cage).evaluate(points);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = GreenCoordinates(cage).evaluate(points);
  }
  EXPECT_TRUE(one.omega == two.omega && one.psi == two.psi);
}

}  // namespace
}  // namespace cagebake
