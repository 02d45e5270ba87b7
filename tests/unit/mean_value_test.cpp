// Mean value coordinates: the properties of methods.md sections 2 and 4.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/triangle_geometry.h"
#include "coordinate_checks.h"
#include "quadrature.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::allCages;

// Tolerances (docs/coordinates.md): partition of unity to 1e-12 (rounding of a normalised
// sum), linear precision to 1e-10 of the diagonal (the bar; we reach ~1e-13).
constexpr double kUnity = 1e-12;
constexpr double kLinear = 1e-10;

void expectCoordinatesValid(const Cage& cage, const std::vector<Vec3>& points, const std::string& name) {
  MeanValueCoordinates mvc(cage);
  MeanValueCoordinates::Workspace ws(cage);
  std::vector<double> l(cage.vertexCount());
  for (const Vec3& x : points) {
    mvc.evaluate(x, l.data(), ws);
    ASSERT_TRUE(testing::allFinite(l.data(), l.size())) << name;
    EXPECT_LE(testing::unityError(l.data(), l.size()), kUnity) << name;
    EXPECT_LE(testing::linearError(cage, l.data(), nullptr, x), kLinear) << name;
  }
}

TEST(MeanValue, BuiltFromATemporaryCageStaysValid) {
  // It keeps its own copy of the cage (a reference to a temporary would dangle: ASan catches it).
  const MeanValueCoordinates mvc(makeCage(testing::lPrismMesh(), "l"));
  const Cage cage = makeCage(testing::lPrismMesh(), "l");
  const auto points = testing::samplePoints(cage, 50, true, 0.0, 31);
  const std::vector<double> l = mvc.evaluate(points);
  for (std::size_t p = 0; p < points.size(); ++p)
    EXPECT_LE(testing::linearError(cage, l.data() + p * cage.vertexCount(), nullptr, points[p]), kLinear);
}

TEST(MeanValue, PartitionOfUnityAndLinearPrecisionInside) {
  for (const auto& c : allCages()) expectCoordinatesValid(c.cage, testing::samplePoints(c.cage, 200, true, 0.0, 1), c.name);
}

TEST(MeanValue, PartitionOfUnityAndLinearPrecisionOutside) {
  for (const auto& c : allCages()) expectCoordinatesValid(c.cage, testing::samplePoints(c.cage, 200, false, 0.0, 2), c.name);
}

TEST(MeanValue, PointsNearTheSurface) {
  // Within a voxel-like distance (1e-3 .. 1e-9 of the diagonal) above and below faces.
  for (const auto& c : allCages()) {
    std::vector<Vec3> points;
    for (std::size_t t = 0; t < c.cage.triangleCount(); ++t) {
      const Triangle& tri = c.cage.triangles[t];
      const Vec3 centre = (1.0 / 3.0) * (c.cage.vertices[tri[0]] + c.cage.vertices[tri[1]] + c.cage.vertices[tri[2]]);
      for (double d : {1e-3, 1e-6, 1e-9, -1e-9, -1e-6, -1e-3}) points.push_back(centre - d * c.cage.diagonal * c.cage.normals[t]);
    }
    expectCoordinatesValid(c.cage, points, c.name);
  }
}

TEST(MeanValue, TetrahedronGivesBarycentricCoordinates) {
  const Cage cage = makeCage(testing::tetrahedronMesh(), "tet");
  MeanValueCoordinates mvc(cage);
  MeanValueCoordinates::Workspace ws(cage);
  double l[4];
  for (const Vec3& x : testing::samplePoints(cage, 100, true, 0.0, 3)) {
    mvc.evaluate(x, l, ws);
    const double expected[4] = {1.0 - x.x - x.y - x.z, x.x, x.y, x.z};
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(l[i], expected[i], 1e-12);
  }
}

TEST(MeanValue, InterpolatesOnFacesEdgesAndVertices) {
  for (const auto& c : allCages()) {
    const Cage& cage = c.cage;
    MeanValueCoordinates mvc(cage);
    MeanValueCoordinates::Workspace ws(cage);
    std::vector<double> l(cage.vertexCount());
    for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
      const Triangle& tri = cage.triangles[t];
      for (const Vec3& b : {Vec3{0.2, 0.3, 0.5}, Vec3{0.5, 0.5, 0.0}, Vec3{1.0, 0.0, 0.0}}) {
        const Vec3 x = b.x * cage.vertices[tri[0]] + b.y * cage.vertices[tri[1]] + b.z * cage.vertices[tri[2]];
        mvc.evaluate(x, l.data(), ws);
        ASSERT_TRUE(testing::allFinite(l.data(), l.size()));
        // The point's own interpolant: sum lambda_i v_i = x, and only this face's (or an
        // adjacent face's, on edges and vertices) vertices carry weight.
        EXPECT_LE(testing::linearError(cage, l.data(), nullptr, x), 1e-12) << c.name;
        double elsewhere = 0.0;
        for (std::size_t i = 0; i < l.size(); ++i)
          if (i != tri[0] && i != tri[1] && i != tri[2]) elsewhere += std::abs(l[i]);
        EXPECT_LE(elsewhere, 1e-12) << c.name;
      }
    }
  }
}

TEST(MeanValue, PositiveInsideConvexCages) {
  for (const auto& c : allCages()) {
    if (!c.convex) continue;
    MeanValueCoordinates mvc(c.cage);
    MeanValueCoordinates::Workspace ws(c.cage);
    std::vector<double> l(c.cage.vertexCount());
    for (const Vec3& x : testing::samplePoints(c.cage, 100, true, 1e-6, 4)) {
      mvc.evaluate(x, l.data(), ws);
      for (double v : l) EXPECT_GT(v, 0.0) << c.name;
    }
  }
}

TEST(MeanValue, NegativeSomewhereInsideNonConvexCages) {
  // Not a defect but a documented property: in the U prism the far limb pulls weights
  // below zero.
  const Cage cage = makeCage(testing::uPrismMesh(), "u");
  MeanValueCoordinates mvc(cage);
  const auto l = mvc.evaluate(testing::samplePoints(cage, 400, true, 0.0, 5));
  EXPECT_LT(*std::min_element(l.begin(), l.end()), 0.0);
}

TEST(MeanValue, PointsOnFacePlanesAndEdgeLines) {
  // The L prism's inner faces have planes that cut through the interior: points exactly on
  // them, and on the line through an inner vertical edge.
  const Cage cage = makeCage(testing::lPrismMesh(), "l");
  std::vector<Vec3> points = {{0.5, 1.0, 0.4}, {1.0, 0.5, 0.4}, {1.0, 1.0, 0.2}, {0.25, 1.0, 0.0 + 0.8 * 0.5},
                              {1.0, 0.0 + 1e-3, 0.4}};
  expectCoordinatesValid(cage, points, "l_prism planes");
}

TEST(MeanValue, AgreesWithQuadratureOfTheDefinition) {
  // Points at least 0.1% of the diagonal from the surface, inside and outside.
  for (const auto& c : allCages()) {
    if (c.cage.triangleCount() > 40) continue;  // quadrature cost; the sphere is covered below
    MeanValueCoordinates mvc(c.cage);
    MeanValueCoordinates::Workspace ws(c.cage);
    std::vector<double> l(c.cage.vertexCount());
    auto points = testing::samplePoints(c.cage, 3, true, 1e-3, 6);
    const auto outside = testing::samplePoints(c.cage, 2, false, 1e-3, 7, 0.2);
    points.insert(points.end(), outside.begin(), outside.end());
    for (const Vec3& x : points) {
      mvc.evaluate(x, l.data(), ws);
      const auto q = testing::meanValueByQuadrature(c.cage, x, 1e-11 / c.cage.diagonal);
      for (std::size_t i = 0; i < l.size(); ++i) EXPECT_NEAR(l[i], q[i], 1e-8) << c.name << " vertex " << i;
    }
  }
}

TEST(MeanValue, AgreesWithQuadratureOnTheIcosphere) {
  const Cage cage = makeCage(testing::icosphereMesh(1), "ico42");
  MeanValueCoordinates mvc(cage);
  MeanValueCoordinates::Workspace ws(cage);
  std::vector<double> l(cage.vertexCount());
  for (const Vec3& x : {Vec3{0.1, 0.2, -0.3}, Vec3{0.0, 0.0, 0.97}}) {
    mvc.evaluate(x, l.data(), ws);
    const auto q = testing::meanValueByQuadrature(cage, x, 1e-11);
    for (std::size_t i = 0; i < l.size(); ++i) EXPECT_NEAR(l[i], q[i], 1e-8);
  }
}

TEST(MeanValue, UnreferencedVerticesGetNoWeight) {
  // Even a point exactly on the stray vertex: it is not part of the surface.
  TriangleMesh mesh = testing::cubeMesh();
  mesh.points.push_back({0.5, 0.5, 0.5});
  const Cage cage = makeCage(mesh, "cube+stray");
  MeanValueCoordinates mvc(cage);
  MeanValueCoordinates::Workspace ws(cage);
  std::vector<double> l(cage.vertexCount());
  for (const Vec3& x : {Vec3{0.5, 0.5, 0.5}, Vec3{0.2, 0.7, 0.4}}) {
    mvc.evaluate(x, l.data(), ws);
    EXPECT_EQ(l[8], 0.0);
    EXPECT_LE(testing::unityError(l.data(), l.size()), kUnity);
    EXPECT_LE(testing::linearError(cage, l.data(), nullptr, x), kLinear);
  }
}

TEST(MeanValue, SameResultForAnyThreadCount) {
  const Cage cage = makeCage(testing::icosphereMesh(2), "ico");
  const auto points = testing::samplePoints(cage, 2000, true, 0.0, 8);
  std::vector<double> one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = MeanValueCoordinates(cage).evaluate(points);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = MeanValueCoordinates(cage).evaluate(points);
  }
  EXPECT_TRUE(one == two);
}

}  // namespace
}  // namespace cagebake
