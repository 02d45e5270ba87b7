// A posed cage whose polygons are the rest cage's in another order, or rotated within a
// polygon, has the rest topology (posed_cage.h); another connectivity, vertex order or a
// reversed polygon has not.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/posed_cage.h"

namespace cagebake {
namespace {

// The unit cube as 6 outward quads (polygons, as a file lists them).
PolygonMesh quadCube() {
  PolygonMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const std::vector<std::vector<std::uint32_t>> quads = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                         {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}};
  for (const auto& q : quads) {
    m.faceIndices.insert(m.faceIndices.end(), q.begin(), q.end());
    m.faceOffsets.push_back(std::uint32_t(m.faceIndices.size()));
  }
  return m;
}

PolygonMesh withFaces(const PolygonMesh& base, const std::vector<std::vector<std::uint32_t>>& faces) {
  PolygonMesh m;
  m.points = base.points;
  for (const auto& f : faces) {
    m.faceIndices.insert(m.faceIndices.end(), f.begin(), f.end());
    m.faceOffsets.push_back(std::uint32_t(m.faceIndices.size()));
  }
  return m;
}

std::vector<std::vector<std::uint32_t>> facesOf(const PolygonMesh& m) {
  std::vector<std::vector<std::uint32_t>> out;
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    out.emplace_back(m.faceIndices.begin() + m.faceOffsets[f], m.faceIndices.begin() + m.faceOffsets[f + 1]);
  return out;
}

TEST(PosedCage, TheRestCageItselfMatchesFaceForFace) {
  const PolygonMesh rest = quadCube();
  const auto match = matchPosedFaces(rest, 8, triangulate(rest).triangles);
  ASSERT_EQ(match.size(), 6u);
  for (std::uint32_t f = 0; f < 6; ++f) EXPECT_EQ(match[f], (std::vector<std::uint32_t>{2 * f, 2 * f + 1}));
}

TEST(PosedCage, ReorderedAndRotatedPolygonsMatch) {
  const PolygonMesh rest = quadCube();
  const auto restTriangles = triangulate(rest).triangles;
  auto faces = facesOf(rest);
  std::reverse(faces.begin(), faces.end());
  for (std::size_t f = 0; f < faces.size(); ++f)  // rotate each quad by f steps (both diagonals occur)
    std::rotate(faces[f].begin(), faces[f].begin() + std::ptrdiff_t(f % 4), faces[f].end());
  const PolygonMesh posed = withFaces(rest, faces);
  EXPECT_NE(triangulate(posed).triangles, restTriangles);  // a plain comparison would refuse it
  const auto match = matchPosedFaces(posed, 8, restTriangles);
  ASSERT_EQ(match.size(), 6u);
  std::vector<std::uint32_t> all;
  for (const auto& m : match) all.insert(all.end(), m.begin(), m.end());
  std::sort(all.begin(), all.end());
  std::vector<std::uint32_t> expected(12);
  std::iota(expected.begin(), expected.end(), 0u);
  EXPECT_EQ(all, expected);  // every rest triangle exactly once
}

TEST(PosedCage, TrianglesOfATriangulatedRestCageMayBeRegroupedIntoItsQuads) {
  const PolygonMesh rest = quadCube();
  PolygonMesh triangles;  // the rest cage as its 12 fan triangles, reversed order, rotated
  triangles.points = rest.points;
  const auto t = triangulate(rest).triangles;
  for (std::size_t i = t.size(); i-- > 0;) {
    triangles.faceIndices.insert(triangles.faceIndices.end(), {t[i][1], t[i][2], t[i][0]});
    triangles.faceOffsets.push_back(std::uint32_t(triangles.faceIndices.size()));
  }
  EXPECT_TRUE(samePosedTopology(triangles, 8, t));
  EXPECT_TRUE(samePosedTopology(rest, 8, triangulate(triangles).triangles));
}

TEST(PosedCage, AnotherConnectivityOrderOrOrientationIsRefused) {
  const PolygonMesh rest = quadCube();
  const auto restTriangles = triangulate(rest).triangles;
  auto reversed = facesOf(rest);
  std::reverse(reversed[2].begin(), reversed[2].end());  // one polygon turned inside out
  EXPECT_FALSE(samePosedTopology(withFaces(rest, reversed), 8, restTriangles));
  auto renumbered = facesOf(rest);  // vertices 0 and 6 swapped in the connectivity
  for (auto& f : renumbered)
    for (auto& v : f) v = v == 0 ? 6 : v == 6 ? 0 : v;
  EXPECT_FALSE(samePosedTopology(withFaces(rest, renumbered), 8, restTriangles));
  auto missing = facesOf(rest);
  missing.pop_back();
  EXPECT_FALSE(samePosedTopology(withFaces(rest, missing), 8, restTriangles));
  auto doubled = facesOf(rest);
  doubled.push_back(doubled.front());
  EXPECT_FALSE(samePosedTopology(withFaces(rest, doubled), 8, restTriangles));
  PolygonMesh fewer = rest;
  fewer.points.pop_back();
  EXPECT_FALSE(samePosedTopology(fewer, 8, restTriangles));
}

}  // namespace
}  // namespace cagebake
