// Cage model: validation names the first offending element; triangulation; fingerprints.
#include <gtest/gtest.h>

#include "cagebake/grids/error.h"
#include "test_cages.h"

namespace cagebake {
namespace {

std::string rejection(TriangleMesh mesh) {
  try {
    makeCage(std::move(mesh), "test");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataError);
    return e.what();
  }
  return "accepted";
}

TEST(CageModel, AcceptsEveryTestCage) { EXPECT_EQ(testing::allCages().size(), 16u); }

TEST(CageModel, RejectsOpenBoundary) {
  TriangleMesh m = testing::cubeMesh();
  m.triangles.pop_back();
  EXPECT_NE(rejection(m).find("open boundary"), std::string::npos);
}

TEST(CageModel, RejectsInconsistentOrientation) {
  TriangleMesh m = testing::cubeMesh();
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  EXPECT_NE(rejection(m).find("inconsistent orientation: triangle 3"), std::string::npos) << rejection(m);
}

TEST(CageModel, RejectsInwardOrientation) {
  TriangleMesh m = testing::cubeMesh();
  for (Triangle& t : m.triangles) std::swap(t[1], t[2]);
  EXPECT_NE(rejection(m).find("oriented inward"), std::string::npos);
}

TEST(CageModel, RejectsAFoldedSurface) {
  // The L prism with its bottom cap ear-clipped through the re-entrant vertex 3 = (1, 1):
  // triangles {5, 2, 1} and {2, 5, 3} share edge (2, 5) and overlap in z = 0.
  TriangleMesh m = testing::lPrismMesh();
  const std::vector<Triangle> foldedBottom = {{5, 1, 0}, {5, 2, 1}, {3, 5, 4}, {2, 5, 3}};
  std::vector<Triangle> t = foldedBottom;
  for (const Triangle& b : foldedBottom) t.push_back({b[0] + 6, b[2] + 6, b[1] + 6});
  for (const Triangle& side : m.triangles)
    if (!(side[0] < 6 && side[1] < 6 && side[2] < 6) && !(side[0] >= 6 && side[1] >= 6 && side[2] >= 6)) t.push_back(side);
  m.triangles = t;
  EXPECT_NE(rejection(m).find("folds onto itself at edge (2, 5)"), std::string::npos) << rejection(m);
  // The same prism with a valid cap triangulation (coplanar neighbours on opposite sides of
  // their shared edges): accepted.
  EXPECT_EQ(rejection(testing::lPrismMesh()), "accepted");
}

TEST(CageModel, RejectsCrossingFaces) {
  // Two closed, outward tetrahedra, the second moved so that it pokes through the first's faces.
  TriangleMesh m = testing::tetrahedronMesh();
  const std::size_t n = m.points.size();
  const std::size_t nt = m.triangles.size();
  for (std::size_t v = 0; v < n; ++v) m.points.push_back(m.points[v] + Vec3{0.3, 0.25, 0.2});
  for (std::size_t t = 0; t < nt; ++t) {
    Triangle tri = m.triangles[t];
    for (auto& v : tri) v += static_cast<std::uint32_t>(n);
    m.triangles.push_back(tri);
  }
  EXPECT_NE(rejection(m).find("intersects itself"), std::string::npos) << rejection(m);
  // Moved clear of the first (and of its bounding box): two disjoint shells, accepted.
  for (std::size_t v = n; v < 2 * n; ++v) m.points[v] += Vec3{3, 0, 0};
  EXPECT_EQ(rejection(m), "accepted");
}

TEST(CageModel, RejectsNonManifoldVertex) {
  TriangleMesh a = testing::tetrahedronMesh();
  TriangleMesh b = testing::transformed(testing::tetrahedronMesh(), 1.0, {0, 0, 0}, {-1, -1, -1});
  // b's vertex 1 is (0, -1, -1)... share vertex 0 of a with vertex 3 of b placed at the origin.
  const std::uint32_t offset = static_cast<std::uint32_t>(a.points.size());
  b = testing::transformed(testing::tetrahedronMesh(), -1.0, {0, 0, 0}, {0, 0, 0});  // point reflection: still outward
  for (const Vec3& p : b.points) a.points.push_back(p);
  for (Triangle t : b.triangles) {
    for (auto& v : t) v = v == 0 ? 0 : v + offset;
    a.triangles.push_back(t);
  }
  EXPECT_NE(rejection(a).find("non-manifold vertex 0"), std::string::npos) << rejection(a);
}

TEST(CageModel, RejectsNonManifoldEdge) {
  TriangleMesh m = testing::cubeMesh();
  m.points.push_back({0.5, -1.0, 0.0});
  m.triangles.push_back({0, 1, 8});
  m.triangles.push_back({1, 0, 8});
  EXPECT_NE(rejection(m).find("non-manifold edge (0, 1)"), std::string::npos) << rejection(m);
}

TEST(CageModel, RejectsDegenerateTriangle) {
  TriangleMesh m = testing::cubeMesh();
  m.triangles[5] = {m.triangles[5][0], m.triangles[5][0], m.triangles[5][2]};
  EXPECT_NE(rejection(m).find("triangle 5"), std::string::npos);
  EXPECT_NE(rejection(m).find("degenerate"), std::string::npos);
}

TEST(CageModel, RejectsNonFiniteCoordinates) {
  TriangleMesh m = testing::cubeMesh();
  m.points[6].y = std::nan("");
  EXPECT_NE(rejection(m).find("vertex 6 has a non-finite coordinate"), std::string::npos);
}

TEST(CageModel, RejectsMissingVertexAndTooFewVertices) {
  TriangleMesh m = testing::cubeMesh();
  m.triangles[2][1] = 99;
  EXPECT_NE(rejection(m).find("references vertex 99"), std::string::npos);
  TriangleMesh tiny;
  tiny.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tiny.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_NE(rejection(tiny).find("at least 4 vertices"), std::string::npos);
}

TEST(CageModel, WarnsAboutUnreferencedVertices) {
  TriangleMesh m = testing::cubeMesh();
  m.points.push_back({5, 5, 5});
  const Cage cage = makeCage(m, "test");
  ASSERT_EQ(cage.unreferencedVertices.size(), 1u);
  EXPECT_EQ(cage.unreferencedVertices[0], 8u);
  EXPECT_EQ(cageWarnings(cage).size(), 1u);
  EXPECT_DOUBLE_EQ(cage.diagonal, std::sqrt(3.0));  // bounds ignore the stray vertex
}

TEST(CageModel, FanTriangulationKeepsOrientation) {
  PolygonMesh quad;
  quad.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.faceIndices = {0, 1, 2, 3};
  quad.faceOffsets = {0, 4};
  const TriangleMesh t = triangulate(quad);
  ASSERT_EQ(t.triangles.size(), 2u);
  EXPECT_EQ(t.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(t.triangles[1], (Triangle{0, 2, 3}));
}

TEST(CageModel, FingerprintsSeeTopologyAndPositions) {
  const Cage a = makeCage(testing::cubeMesh(), "a");
  TriangleMesh moved = testing::cubeMesh();
  moved.points[0].x += 1e-12;
  const Cage b = makeCage(moved, "b");
  EXPECT_EQ(cageFingerprint(a).size(), 16u);
  EXPECT_NE(cageFingerprint(a), cageFingerprint(b));
  EXPECT_EQ(topologyFingerprint(a.vertexCount(), a.triangles), topologyFingerprint(b.vertexCount(), b.triangles));
}

}  // namespace
}  // namespace cagebake
