// Exit 65: cages that are not closed, 2-manifold, consistently and outward oriented,
// non-degenerate and finite; and files that are not meshes at all.
#include <algorithm>
#include <cstdint>
#include <utility>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliBadCage : public CliTest {
 protected:
  // Binds `cage` (written as <name>) to the inside points with MVC and returns the result.
  RunResult bindCage(const std::string& name, const std::string& contents, const std::string& method = "mvc") {
    cage_ = input(name, contents);
    const std::string model = insideModel();
    return run({"bind", cage_, model, "-o", path("w.cbw"), "--method", method});
  }
  std::string cage_;
};

TEST_F(CliBadCage, OpenBoundary) {
  TestMesh m = unitCube();
  m.faces.pop_back();  // one triangle missing: a hole
  expectError(bindCage("open.obj", m.obj()), 65, path("open.obj"), {"open boundary"});
}

TEST_F(CliBadCage, OpenBoundaryWithGreen) {
  TestMesh m = unitCube();
  m.faces.erase(m.faces.begin() + 3);
  expectError(bindCage("open.obj", m.obj(), "green"), 65, path("open.obj"), {"open boundary"});
}

// Two closed tetrahedra sharing exactly one edge (0-1): that edge has four triangles,
// every other edge two, so the file is otherwise closed.
TEST_F(CliBadCage, NonManifoldEdge) {
  TestMesh m = tetrahedron();
  // Second tetrahedron: the first rotated 180 degrees about the x axis (orientation kept).
  m.vertices.push_back({0, -1, 0});  // 4
  m.vertices.push_back({0, 0, -1});  // 5
  for (const auto& f : tetrahedron().faces) {
    std::vector<int> g;
    for (int v : f) g.push_back(v == 2 ? 4 : v == 3 ? 5 : v);
    m.faces.push_back(g);
  }
  expectError(bindCage("fin.obj", m.obj()), 65, path("fin.obj"), {"non-manifold", "edge"});
}

// The unit cube plus a closed "fin" (a tetrahedron) hanging off cube edge (1, 2): the fin
// adds two triangles on that edge.
TEST_F(CliBadCage, NonManifoldEdgeCubeWithFin) {
  TestMesh m = unitCube();
  // Fin tetrahedron (1, 2, a, b) outside the x = 1 face, outward oriented.
  m.vertices.push_back({2, 0.5, -0.5});  // 8 = a
  m.vertices.push_back({2, 0.5, 0.5});   // 9 = b
  // Faces of tetrahedron (p0=1, p1=2, p2=8, p3=9), oriented by signed volume below.
  const std::vector<std::vector<int>> tet = {{1, 8, 2}, {1, 2, 9}, {1, 9, 8}, {2, 8, 9}};
  for (auto f : tet) {
    // Keep each face's normal pointing away from the fin's centroid.
    Point c{0, 0, 0};
    for (int v : {1, 2, 8, 9})
      for (int k = 0; k < 3; ++k) c[k] += 0.25 * m.vertices[v][k];
    const Point& a = m.vertices[f[0]];
    const Point& b = m.vertices[f[1]];
    const Point& d = m.vertices[f[2]];
    const Point u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const Point n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const double s = n[0] * (a[0] - c[0]) + n[1] * (a[1] - c[1]) + n[2] * (a[2] - c[2]);
    if (s < 0) std::swap(f[1], f[2]);
    m.faces.push_back(f);
  }
  expectError(bindCage("fin.obj", m.obj()), 65, path("fin.obj"), {"non-manifold", "edge"});
}

// Two closed tetrahedra sharing exactly one vertex: every edge has two triangles, but the
// shared vertex has two separate fans.
TEST_F(CliBadCage, NonManifoldVertex) {
  TestMesh m = tetrahedron();
  // Second tetrahedron: the first translated by (-1, 0, 0); its vertex 1 lands on vertex 0.
  m.vertices.push_back({-1, 0, 0});  // 4 (translated vertex 0)
  m.vertices.push_back({-1, 1, 0});  // 5 (translated vertex 2)
  m.vertices.push_back({-1, 0, 1});  // 6 (translated vertex 3)
  const int map[4] = {4, 0, 5, 6};
  for (const auto& f : tetrahedron().faces) m.faces.push_back({map[f[0]], map[f[1]], map[f[2]]});
  expectError(bindCage("bowtie.obj", m.obj()), 65, path("bowtie.obj"), {"non-manifold vertex"});
}

TEST_F(CliBadCage, InconsistentOrientation) {
  TestMesh m = unitCube();
  std::reverse(m.faces[4].begin(), m.faces[4].end());
  expectError(bindCage("twisted.obj", m.obj()), 65, path("twisted.obj"), {"inconsistent orientation"});
}

TEST_F(CliBadCage, InwardOrientation) {
  const RunResult r = bindCage("inward.obj", flipped(unitCube()).obj());
  expectError(r, 65, path("inward.obj"), {"oriented inward"});
  const std::vector<std::string> lines = splitLines(r.err);
  ASSERT_EQ(lines.size(), 2u) << "expected a hint line\n" << r.describe();
  EXPECT_TRUE(containsNoCase(lines[1], "flip") || containsNoCase(lines[1], "revers")) << r.describe();
}

TEST_F(CliBadCage, InwardOrientationWithGreen) {
  expectError(bindCage("inward.obj", flipped(tetrahedron()).obj(), "green"), 65, path("inward.obj"),
              {"oriented inward"});
}

// A zero-area sliver in an otherwise closed, consistent cube: vertex 8 is the midpoint of
// edge (0, 1); the front face is split at it and the sliver (0, 1, 8) closes the T-junction.
TEST_F(CliBadCage, DegenerateCollinearTriangle) {
  TestMesh m = unitCube();
  m.vertices.push_back({0.5, 0, 0});  // 8
  m.faces[4] = {0, 8, 5};
  m.faces.push_back({8, 1, 5});
  m.faces.push_back({0, 1, 8});  // collinear: zero area
  expectError(bindCage("sliver.obj", m.obj()), 65, path("sliver.obj"), {"degenerate"});
}

TEST_F(CliBadCage, DegenerateRepeatedIndexOff) {
  TestMesh m = unitCube();
  m.faces.push_back({0, 1, 1});
  expectError(bindCage("repeat.off", m.off()), 65, path("repeat.off"), {"degenerate"});
}

// Fixed: OpenMesh's OBJ reader used to remove the repeated index and then drop the face, so
// "f 1 2 2" vanished and the cage was accepted. cagebake's own OBJ reader keeps it verbatim.
TEST_F(CliBadCage, DegenerateRepeatedIndexObj) {
  TestMesh m = unitCube();
  m.faces.push_back({0, 1, 1});
  expectError(bindCage("repeat.obj", m.obj()), 65, path("repeat.obj"), {"degenerate"});
}

TEST_F(CliBadCage, FaceWithTwoVerticesOff) {
  TestMesh m = unitCube();
  m.faces.push_back({0, 1});
  expectError(bindCage("short.off", m.off()), 65, path("short.off"), {"fewer than 3 vertices"});
}

// Fixed, same cause: "f 1 2" in an OBJ cage used to be dropped silently (exit 0).
TEST_F(CliBadCage, FaceWithTwoVerticesObj) {
  TestMesh m = unitCube();
  m.faces.push_back({0, 1});
  expectError(bindCage("short.obj", m.obj()), 65, path("short.obj"), {"fewer than 3 vertices"});
}

// Fixed: OpenMesh's OBJ reader used to drop a 'v' line it could not parse as three floats
// ("nan", "inf", "1e999"), so the cage lost a vertex and the error named a face index out of
// range instead of the non-finite coordinate.
TEST_F(CliBadCage, NonFiniteCoordinateInObjCage) {
  TestMesh m = unitCube();
  const std::string text = "v nan 0 0\n" + m.obj().substr(m.obj().find('\n') + 1);  // vertex 0 := nan
  expectError(bindCage("nan.obj", text), 65, path("nan.obj"), {"non-finite"});
}

// Fixed, same cause: an unreferenced trailing "v nan 0 0" used to be dropped and the cage
// accepted (exit 0).
TEST_F(CliBadCage, NonFiniteUnreferencedVertexInObjCage) {
  const std::string text = tetrahedron().obj() + "v nan 0 0\n";
  expectError(bindCage("nan.obj", text), 65, path("nan.obj"), {"non-finite"});
}

// Fixed, same family: in an OFF file a "nan" coordinate used to derail OpenMesh's reader and
// the error named a garbage vertex index (e.g. "references vertex 32680").
TEST_F(CliBadCage, NonFiniteCoordinateInOffCage) {
  TestMesh m = tetrahedron();
  std::string text = m.off();
  text.replace(text.find("\n0 0 0\n"), 7, "\nnan 0 0\n");
  expectError(bindCage("nan.off", text), 65, path("nan.off"), {"non-finite"});
}

TEST_F(CliBadCage, FaceReferencesMissingVertex) {
  TestMesh m = tetrahedron();
  m.faces.push_back({0, 1, 8});  // "f 1 2 9" with only 4 vertices
  expectError(bindCage("dangling.obj", m.obj()), 65, path("dangling.obj"), {"references vertex"});
}

TEST_F(CliBadCage, FaceReferencesMissingVertexOff) {
  TestMesh m = tetrahedron();
  m.faces[3] = {1, 2, 7};
  expectError(bindCage("dangling.off", m.off()), 65, path("dangling.off"), {"references vertex"});
}

TEST_F(CliBadCage, FewerThanFourVertices) {
  TestMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}};
  expectError(bindCage("triangle.obj", m.obj()), 65, path("triangle.obj"), {"at least 4 vertices"});
}

TEST_F(CliBadCage, PointListIsNotACage) {
  expectError(bindCage("points.xyz", unitCube().xyz()), 65, path("points.xyz"), {"no faces"});
}

TEST_F(CliBadCage, EmptyCageFile) { expectError(bindCage("empty.obj", ""), 65, path("empty.obj"), {"empty file"}); }

TEST_F(CliBadCage, BinaryGarbageObj) {
  // Deterministic bytes without line breaks or the OBJ keywords 'v' and 'f'.
  std::string garbage;
  std::uint32_t state = 12345;
  while (garbage.size() < 1500) {
    state = state * 1664525u + 1013904223u;
    const char c = static_cast<char>(state >> 24);
    if (c == '\n' || c == '\r' || c == 'v' || c == 'f') continue;
    garbage.push_back(c);
  }
  expectError(bindCage("garbage.obj", garbage), 65, path("garbage.obj"), {"not a mesh"});
}

TEST_F(CliBadCage, TextFileThatIsNotAMesh) {
  expectError(bindCage("notes.obj", "hello world\nthis is not a mesh\n"), 65, path("notes.obj"),
              {"no vertices", "not a mesh"});
}

TEST_F(CliBadCage, TextFileThatIsNotAnOff) {
  expectError(bindCage("notes.off", "hello world\n"), 65, path("notes.off"), {"not a readable"});
}

TEST_F(CliBadCage, UnsupportedExtension) {
  const RunResult r = bindCage("cage.foo", unitCube().obj());
  expectError(r, 65, path("cage.foo"), {"unsupported extension", ".foo"});
}

TEST_F(CliBadCage, AllVerticesCoincide) {
  TestMesh m = tetrahedron();
  for (Point& p : m.vertices) p = {1, 1, 1};
  expectError(bindCage("point.obj", m.obj()), 65, path("point.obj"), {"no extent"});
}

}  // namespace
}  // namespace cagebake_cli_test
