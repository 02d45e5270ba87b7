// `cagebake deform` with a posed cage whose polygons are the rest cage's in another order, or
// rotated within a polygon (posed_cage.h, docs/cli.md "deform"): it deforms, bitwise as with the
// rest cage's own face order, for harmonic, mean value and Green coordinates; another
// connectivity, vertex count or vertex order is refused (65).
#include <algorithm>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

// The unit cube as 6 outward quads, vertices `v`.
std::string quadCubeObj(const std::vector<Point>& v, const std::vector<std::vector<int>>& quads) {
  TestMesh m;
  m.vertices = v;
  m.faces = quads;
  return m.obj();
}

const std::vector<Point> kRest = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const std::vector<std::vector<int>> kQuads = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                              {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}};

// A pose: a shear and a pulled corner.
std::vector<Point> posedVertices() {
  std::vector<Point> v = kRest;
  for (Point& p : v) p[0] += 0.3 * p[2];
  v[6] = {1.6, 1.4, 1.3};
  return v;
}

// kQuads listed backwards, quad f rotated by f steps (both diagonals of the fan occur).
std::vector<std::vector<int>> reorderedQuads() {
  std::vector<std::vector<int>> q(kQuads.rbegin(), kQuads.rend());
  for (std::size_t f = 0; f < q.size(); ++f) std::rotate(q[f].begin(), q[f].begin() + std::ptrdiff_t(f % 4), q[f].end());
  return q;
}

class CliPosedOrder : public CliTest {
 protected:
  // Weights of `method` bound from the quad cube to points inside it.
  std::string weights(const std::string& method) {
    const std::string cage = input("rest.obj", quadCubeObj(kRest, kQuads)), model = insideModel();
    const std::string out = path(method + ".cbw");
    RunResult r;
    if (method == "harmonic") {
      r = run({"bake", cage, "-o", path("rest.vdb"), "--resolution", "16", "--quiet"});
      EXPECT_EQ(r.exitCode, 0) << r.describe();
      r = run({"bind", path("rest.vdb"), model, "-o", out, "--quiet"});
    } else {
      r = run({"bind", cage, model, "-o", out, "--method", method, "--quiet"});
    }
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return out;
  }
};

TEST_F(CliPosedOrder, ReorderedAndRotatedPolygonsDeformBitwiseAsTheRestOrder) {
  const std::string restOrder = input("posed.obj", quadCubeObj(posedVertices(), kQuads));
  const std::string reordered = input("posed_reordered.obj", quadCubeObj(posedVertices(), reorderedQuads()));
  for (const std::string method : {"harmonic", "mvc", "green"}) {
    SCOPED_TRACE(method);
    const std::string w = weights(method);
    const RunResult a = run({"deform", w, restOrder, "-o", path(method + "_a.obj")});
    ASSERT_EQ(a.exitCode, 0) << a.describe();
    const RunResult b = run({"deform", w, reordered, "-o", path(method + "_b.obj")});
    ASSERT_EQ(b.exitCode, 0) << b.describe();
    const std::string out = readFile(path(method + "_a.obj"));
    EXPECT_EQ(readFile(path(method + "_b.obj")), out);
    // And the pose did move the model (the comparison is not between two rest models).
    const RunResult rest = run({"deform", w, path("rest.obj"), "-o", path(method + "_rest.obj")});
    ASSERT_EQ(rest.exitCode, 0) << rest.describe();
    EXPECT_NE(out, readFile(path(method + "_rest.obj")));
  }
}

TEST_F(CliPosedOrder, AnotherConnectivityVertexOrderOrOrientationIsRefused) {
  const std::string w = weights("mvc");
  std::vector<std::vector<int>> reversed = kQuads;
  std::reverse(reversed[2].begin(), reversed[2].end());
  std::vector<Point> swappedPoints = posedVertices();
  std::swap(swappedPoints[0], swappedPoints[6]);
  std::vector<std::vector<int>> swappedFaces = kQuads;  // the same cube with vertices 0 and 6 renumbered
  for (auto& f : swappedFaces)
    for (int& v : f) v = v == 0 ? 6 : v == 6 ? 0 : v;
  std::vector<Point> nine = posedVertices();
  nine.push_back({0.5, 0.5, 0.5});
  const struct {
    const char* name;
    std::string text;
    const char* phrase;
  } cases[] = {
      {"reversed.obj", quadCubeObj(posedVertices(), reversed), "topology differs"},
      {"renumbered.obj", quadCubeObj(swappedPoints, swappedFaces), "topology differs"},
      {"missing.obj", quadCubeObj(posedVertices(), {kQuads.begin(), kQuads.end() - 1}), "topology differs"},
      {"nine.obj", quadCubeObj(nine, kQuads), "9 vertices"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string posed = input(c.name, c.text);
    expectError(run({"deform", w, posed, "-o", path("out.obj")}), 65, posed, {c.phrase});
  }
}

}  // namespace
}  // namespace cagebake_cli_test
