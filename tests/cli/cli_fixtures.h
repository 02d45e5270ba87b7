// Test inputs generated in code, and the CliTest fixture every CLI test derives from.
//
// Meshes are tiny and written as OBJ text. The unit cube is 8 vertices and 12 triangles,
// counter-clockwise seen from outside (outward normals); the tetrahedron is the corner
// tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), also outward.
#pragma once

#include <gtest/gtest.h>

#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace cagebake_cli_test {

struct TestMesh {
  std::vector<Point> vertices;
  std::vector<std::vector<int>> faces;  // 0-based vertex indices

  std::string obj() const;  // "v x y z" (17 digits) and 1-based "f a b c" lines
  std::string off() const;
  std::string xyz() const;  // vertices only
};

TestMesh unitCube();
TestMesh tetrahedron();
// `mesh` with the vertex order of every face reversed.
TestMesh flipped(TestMesh mesh);
// `mesh` with every coordinate multiplied by s.
TestMesh scaled(TestMesh mesh, double s);

// Points strictly inside the unit cube, with coordinates that are not binary fractions
// (so any single-precision round trip shows up at 1e-9).
std::vector<Point> insideCubePoints();
// n^3 points on a regular grid strictly inside the unit cube.
std::vector<Point> cubeGridPoints(int n);
std::string xyzText(const std::vector<Point>& points);

// max_i |a_i - b_i| over all coordinates; +inf when the sizes differ.
double maxDifference(const std::vector<Point>& a, const std::vector<Point>& b);

// `cagebake bake` options for a three-level adaptive bake of the unit cube at 40 (voxel 0.025):
// --levels 3 with the layout the adaptive default replaced (no grading toward every edge, no
// level growth). With the default layout (--edge-grade 2.5 --level-growth 4) level 2 starts 40
// fine voxels from every cage edge, the faces' diagonals included: measured, the cube has no
// level-2 leaf at 40, 64, 80 or 96, and at 40 its 64 level-1 leaves are baked uniformly (level 0
// covers > 90%). The tests of the version-2 file need all three levels, in about a second.
inline const std::vector<std::string> kCubeThreeLevels = {"--levels", "3", "--edge-grade", "0", "--level-growth", "0"};
// a followed by b.
inline std::vector<std::string> withArgs(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

class CliTest : public ::testing::Test {
 protected:
  // Writes `contents` to <dir>/<name>; returns the full path.
  std::string input(const std::string& name, const std::string& contents);
  std::string path(const std::string& name) const { return dir_.file(name); }

  // Runs cagebake; remembers the directory's entries before the run for expectNoNewFiles().
  RunResult run(const std::vector<std::string>& args, const std::vector<std::string>& env = {}, ChildLimit limit = {});

  // Starts cagebake in the background with CAGEBAKE_TEST_PAUSE_BEFORE_COMMIT=30 (stdout and
  // stderr to /dev/null) and waits until an entry of the test directory starts with `prefix`
  // (its finished temporary file, waiting for the rename). Returns the pid, or -1 after a test
  // failure when no such entry appeared within 30 s; the caller signals and reaps it.
  pid_t startPausedBeforeCommit(const std::vector<std::string>& args, const std::string& prefix);

  // The common inputs: the unit cube cage, inside points, and good weights bound to them.
  std::string cubeCage();            // cube.obj
  std::string insideModel();         // model.xyz
  std::string boundWeights(const std::string& method = "mvc");  // <method>.cbw from cube + model

  // Asserts the documented failure shape:
  //  - exit code `code`, no crash;
  //  - stderr has 1 or 2 lines: "cagebake: error: ..." then optionally "hint: ...";
  //  - the first line contains `file` (skipped when empty) and every phrase (case-insensitive);
  //  - no new file or temporary appeared in the test directory during the run.
  void expectError(const RunResult& r, int code, const std::string& file,
                   std::initializer_list<std::string> phrases);
  // No entry of the test directory appeared during the last run().
  void expectNoNewFiles();

  TempDir dir_;
  std::set<std::string> before_;
};

}  // namespace cagebake_cli_test
