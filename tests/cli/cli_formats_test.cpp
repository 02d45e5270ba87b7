// Mesh formats through the CLI: every extension the conventions list must round-trip
// through `deform` output and `bind` input.
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliFormats : public CliTest {
 protected:
  // Binds a model with faces (so mesh writers have faces to write), returns the weights.
  std::string boundMeshModel() {
    TestMesh model = tetrahedron();
    for (Point& p : model.vertices) p = {0.25 + 0.5 * p[0], 0.25 + 0.5 * p[1], 0.25 + 0.5 * p[2]};  // exact in float
    model_ = model.vertices;
    const std::string cage = cubeCage(), m = input("model.off", model.off()), w = path("w.cbw");
    const RunResult r = runCagebake({"bind", cage, m, "-o", w, "--method", "mvc"});
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return w;
  }

  // Deforms to out.<ext> at rest, then reads it back with `info` (vertex and face counts).
  void roundTrip(const std::string& ext) {
    const std::string w = boundMeshModel(), out = path("out." + ext);
    const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
    ASSERT_FALSE(r.signaled) << "cagebake crashed writing ." << ext << "\n" << r.describe();
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    ASSERT_TRUE(fileExists(out));
    std::set<std::string> expected = before_;
    expected.insert("out." + ext);
    EXPECT_EQ(dir_.entries(), expected) << "temporary file left behind";
    const RunResult info = run({"info", out});
    ASSERT_EQ(info.exitCode, 0) << info.describe();
    EXPECT_NE(info.out.find("vertices: 4"), std::string::npos) << info.describe();
    EXPECT_NE(info.out.find("faces: 4"), std::string::npos) << info.describe();
  }

  std::vector<Point> model_;
};

TEST_F(CliFormats, DeformWritesObj) { roundTrip("obj"); }
TEST_F(CliFormats, DeformWritesOff) { roundTrip("off"); }
TEST_F(CliFormats, DeformWritesStl) {
  // STL stores triangles only; OpenMesh's STL reader merges the repeated corners back into
  // 4 vertices.
  roundTrip("stl");
}

// Fixed: `-o out.ply` and `-o out.om` used to die with SIGSEGV inside OpenMesh's PLY and OM
// writers (fed through a raw exporter without a kernel), leaving ".out.ply.tmp-<pid>-0"
// behind. .ply now has its own writer; .om is written from a real OpenMesh PolyMesh.
TEST_F(CliFormats, DeformWritesPly) { roundTrip("ply"); }
TEST_F(CliFormats, DeformWritesOm) { roundTrip("om"); }

TEST_F(CliFormats, DeformWritesXyz) {
  const std::string w = boundMeshModel(), out = path("out.xyz");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), model_), 1e-9);
}

TEST_F(CliFormats, CageAsOff) {
  const std::string cage = input("cube.off", unitCube().off()), model = insideModel();
  const RunResult r = run({"bind", cage, model, "-o", path("w.cbw"), "--method", "green"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

TEST_F(CliFormats, QuadCageIsTriangulated) {
  TestMesh quads;
  quads.vertices = unitCube().vertices;
  quads.faces = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  const std::string cage = input("quads.obj", quads.obj()), model = insideModel();
  const RunResult info = run({"info", cage});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("triangles_after_triangulation: 12"), std::string::npos) << info.describe();
  EXPECT_NE(info.out.find("valid_cage: true"), std::string::npos) << info.describe();
  const std::string w = path("w.cbw"), out = path("out.xyz");
  ASSERT_EQ(run({"bind", cage, model, "-o", w, "--method", "mvc"}).exitCode, 0);
  // The quad cage deforms the bound model; at rest it reproduces it.
  const RunResult r = run({"deform", w, cage, "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), insideCubePoints()), 1e-9);
}

}  // namespace
}  // namespace cagebake_cli_test
