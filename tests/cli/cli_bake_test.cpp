// cagebake bake: success path and its statistics, determinism, the .vdb opening in OpenVDB's
// own tool, and every refusal (usage, bad cage, memory, missed tolerance) leaving no file.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

double diagonalOf(const std::vector<Point>& v) {
  Point lo = v.front(), hi = v.front();
  for (const Point& p : v)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

class CliBake : public CliTest {};

TEST_F(CliBake, BakesACubeAndReportsItsStatistics) {
  const std::string cage = cubeCage(), out = path("cube.vdb");
  const RunResult r = run({"bake", cage, "-o", out, "--resolution", "24", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.err, "");  // no progress display when stderr is not a terminal
  ASSERT_TRUE(fileExists(out));
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["command"], "bake");
  EXPECT_EQ(j["cage_vertices"], 8);
  const auto& s = j["solver"];
  EXPECT_GT(s["voxels"]["unknowns"].get<long>(), 24 * 24 * 24 / 2);
  EXPECT_GT(s["voxels"]["band"].get<long>(), 0);
  EXPECT_EQ(s["voxels"]["band_unresolved"], 0);
  EXPECT_LE(s["iterations_max"].get<int>(), 30);
  EXPECT_EQ(s["iterations_per_vertex"].size(), 8u);
  EXPECT_LE(s["residual_max"].get<double>(), 1e-8);
  EXPECT_LE(s["max_unity_error"].get<double>(), 1e-6);
  EXPECT_LE(s["max_linear_error"].get<double>(), 1e-5 * std::sqrt(3.0));
  for (const char* phase : {"voxelize", "system", "solve", "band", "grids", "sdf", "write"}) EXPECT_TRUE(s["seconds"].contains(phase)) << phase;
  EXPECT_GT(j["peak_rss_bytes"].get<double>(), 0);
  EXPECT_GT(j["file_bytes"].get<double>(), 1000);
}

TEST_F(CliBake, FileIsBitwiseIdenticalForAnyThreadCount) {
  const std::string cage = input("tet.obj", tetrahedron().obj());
  const RunResult a = run({"bake", cage, "-o", path("a.vdb"), "--resolution", "30", "--threads", "1", "--quiet"});
  const RunResult b = run({"bake", cage, "-o", path("b.vdb"), "--resolution", "30", "--threads", "2", "--quiet"});
  ASSERT_EQ(a.exitCode, 0) << a.describe();
  ASSERT_EQ(b.exitCode, 0) << b.describe();
  EXPECT_EQ(a.out, "");
  EXPECT_TRUE(readFile(path("a.vdb")) == readFile(path("b.vdb")));
}

TEST_F(CliBake, OpensInOpenVdbsOwnTool) {
  const char* tool = "/usr/bin/vdb_print";
  if (!fileExists(tool)) GTEST_SKIP() << "vdb_print not installed (Debian package libopenvdb-tools)";
  const std::string out = path("cube.vdb");
  ASSERT_EQ(run({"bake", cubeCage(), "-o", out, "--resolution", "16", "--quiet"}).exitCode, 0);
  const auto [status, text] = shellOutput(std::string(tool) + " -l '" + out + "'");
  EXPECT_EQ(status, 0) << text;
  for (const char* name : {"w.0", "w.7", "cage.sdf", "cagebake.format: cagebake-harmonic-bake", "cagebake.cage_fingerprint"})
    EXPECT_NE(text.find(name), std::string::npos) << name << " missing in:\n" << text.substr(0, 2000);
}

// The uniform bake's memory plan (--levels 1; the adaptive bake's refusals: CliAdaptiveBake).
TEST_F(CliBake, RefusesABakeThatWouldNotFitInMemory) {
  const RunResult r = run({"bake", cubeCage(), "-o", path("big.vdb"), "--resolution", "1024", "--max-memory", "64M", "--levels", "1"});
  expectError(r, 69, "cube.obj", {"resolution 1024", "needs about", "even solving one cage vertex at a time", "over the limit of 64.0 MiB"});
  // The hint names the highest resolution that fits the same limit: it bakes, one more does not.
  const std::string::size_type at = r.err.find("hint: resolution ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const int fits = std::atoi(r.err.c_str() + at + std::strlen("hint: resolution "));
  ASSERT_GT(fits, 16);
  ASSERT_LT(fits, 1024);
  EXPECT_EQ(run({"bake", cubeCage(), "-o", path("fits.vdb"), "--resolution", std::to_string(fits), "--max-memory", "64M", "--levels", "1",
                 "--quiet"}).exitCode, 0);
  const RunResult over =
      run({"bake", cubeCage(), "-o", path("over.vdb"), "--resolution", std::to_string(fits + 1), "--max-memory", "64M", "--levels", "1"});
  expectError(over, 69, "cube.obj", {"needs about"});
  EXPECT_NE(over.err.find("hint: resolution " + std::to_string(fits) + " fits"), std::string::npos) << over.err;
  EXPECT_NE(over.err.find("or raise the memory limit (--resolution, --max-memory)"), std::string::npos) << over.err;
  const RunResult tiny = run({"bake", cubeCage(), "-o", path("tiny.vdb"), "--max-memory", "1K", "--levels", "1"});
  expectError(tiny, 69, "cube.obj", {"needs about"});
  EXPECT_NE(tiny.err.find("hint: raise the memory limit: not even resolution 4 fits (--resolution, --max-memory)"), std::string::npos) << tiny.err;
}

// A UV sphere with many vertices: at a low resolution its weight grids are mostly OpenVDB's
// fixed internal nodes (~0.3 MB each), which an estimate per stored value missed (a 642-vertex
// cage at 32 peaked at 374 MiB against an estimate of ~110 MB).
static TestMesh uvSphere(int rings, int segments) {
  TestMesh m;
  const double pi = 3.14159265358979323846;
  m.vertices.push_back({0, 0, 1});
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double theta = pi * r / rings, phi = 2 * pi * s / segments;
      m.vertices.push_back({std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)});
    }
  m.vertices.push_back({0, 0, -1});
  const int south = int(m.vertices.size()) - 1;
  auto at = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) {
    m.faces.push_back({0, at(1, s), at(1, s + 1)});
    for (int r = 1; r + 1 < rings; ++r) {
      m.faces.push_back({at(r, s), at(r + 1, s), at(r + 1, s + 1)});
      m.faces.push_back({at(r, s), at(r + 1, s + 1), at(r, s + 1)});
    }
    m.faces.push_back({at(rings - 1, s), south, at(rings - 1, s + 1)});
  }
  return m;
}

TEST_F(CliBake, MemoryEstimateBoundsThePeakOfAManyVertexBake) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan's shadow memory and quarantine are not in the estimate (peak 2.6x it measured)";
#endif
  const std::string cage = input("sphere.obj", uvSphere(16, 32).obj());  // 482 vertices
  const RunResult r = run({"bake", cage, "-o", path("sphere.vdb"), "--resolution", "24", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cage_vertices"], 482);
  EXPECT_LE(j["peak_rss_bytes"].get<double>(), j["estimated_bytes"].get<double>());
}

// The L prism's 270-degree edge gets the refined patch (docs/harmonic.md "Re-entrant edges");
// --no-edge-refinement turns it off, and a memory limit that the patch would break drops the
// patch (saying so) before it narrows the blocks.
// The L prism, 0.5 thick: one 270-degree edge along z.
TestMesh lPrismMesh() {
  TestMesh l;
  const double profile[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (double z : {0.0, 0.5})
    for (const auto& p : profile) l.vertices.push_back({p[0], p[1], z});
  for (const auto& t : std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}}) {
    l.faces.push_back({t[0], t[2], t[1]});
    l.faces.push_back({t[0] + 6, t[1] + 6, t[2] + 6});
  }
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    l.faces.push_back({i, j, j + 6});
    l.faces.push_back({i, j + 6, i + 6});
  }
  return l;
}

TEST_F(CliBake, ReentrantEdgesAreRefinedUnlessTurnedOffOrOverTheMemoryLimit) {
  const std::string cage = input("l.obj", lPrismMesh().obj());
  const RunResult refined = run({"bake", cage, "-o", path("refined.vdb"), "--resolution", "32", "--json"});
  ASSERT_EQ(refined.exitCode, 0) << refined.describe();
  const auto r = nlohmann::json::parse(refined.out);
  EXPECT_GT(r["solver"]["refined"]["unknowns"].get<long>(), 0);
  EXPECT_GT(r["solver"]["refined"]["samples"].get<long>(), 0);
  EXPECT_EQ(r["solver"]["refined"]["over_budget"], false);

  const RunResult plain = run({"bake", cage, "-o", path("plain.vdb"), "--resolution", "32", "--json", "--no-edge-refinement"});
  ASSERT_EQ(plain.exitCode, 0) << plain.describe();
  const auto p = nlohmann::json::parse(plain.out);
  EXPECT_EQ(p["solver"]["refined"]["unknowns"], 0);
  const double withPatch = r["estimated_bytes"].get<double>(), without = p["estimated_bytes"].get<double>();
  ASSERT_LT(without, withPatch);

  const std::string limit = std::to_string(long(0.5 * (withPatch + without) / 1024)) + "K";
  const RunResult tight = run({"bake", cage, "-o", path("tight.vdb"), "--resolution", "32", "--max-memory", limit, "--json"});
  ASSERT_EQ(tight.exitCode, 0) << tight.describe();
  const auto t = nlohmann::json::parse(tight.out);
  EXPECT_EQ(t["solver"]["refined"]["unknowns"], 0);
  EXPECT_EQ(t["edge_refinement"], "dropped for memory");
  EXPECT_EQ(r["edge_refinement"], "on");
  EXPECT_EQ(p["edge_refinement"], "off");
  EXPECT_EQ(t["block_lanes"], p["block_lanes"]);
  const RunResult said = run({"bake", cage, "-o", path("said.vdb"), "--resolution", "32", "--max-memory", limit});
  ASSERT_EQ(said.exitCode, 0) << said.describe();
  EXPECT_NE(said.out.find("memory: no refined patch around re-entrant edges"), std::string::npos) << said.out;
}

// A limit below the default block's estimate but above one vertex at a time's: the bake goes
// ahead in narrower blocks (saying so, and in --json) instead of refusing.
TEST_F(CliBake, TightMemoryLimitSolvesFewerVerticesAtATime) {
  const std::string cage = cubeCage();
  const RunResult wide = run({"bake", cage, "-o", path("wide.vdb"), "--resolution", "48", "--json"});
  ASSERT_EQ(wide.exitCode, 0) << wide.describe();
  const auto w = nlohmann::json::parse(wide.out);
  EXPECT_EQ(w["block_lanes"], 8);  // min(16, vertices)
  const double widest = w["estimated_bytes"].get<double>();
  const std::string limit = std::to_string(long(0.9 * widest / 1024)) + "K";
  const RunResult tight = run({"bake", cage, "-o", path("tight.vdb"), "--resolution", "48", "--max-memory", limit, "--json"});
  ASSERT_EQ(tight.exitCode, 0) << tight.describe();
  const auto t = nlohmann::json::parse(tight.out);
  EXPECT_LT(t["block_lanes"].get<int>(), 8);
  EXPECT_LE(t["estimated_bytes"].get<double>(), 0.9 * widest);
  EXPECT_EQ(t["solver"]["iterations_per_vertex"], w["solver"]["iterations_per_vertex"]);
  const RunResult said = run({"bake", cage, "-o", path("said.vdb"), "--resolution", "48", "--max-memory", limit});
  ASSERT_EQ(said.exitCode, 0) << said.describe();
  EXPECT_NE(said.out.find("at a time (blocks of 8 would need about"), std::string::npos) << said.out;
}

TEST_F(CliBake, MissedToleranceExitsOneNamingTheVertexUnlessAllowed) {
  const std::string cage = cubeCage();
  const RunResult r = run({"bake", cage, "-o", path("x.vdb"), "--resolution", "20", "--max-iterations", "1"});
  expectError(r, 1, "cube.obj", {"cage vertex", "did not converge", "residual", "after 1 iterations"});
  const RunResult ok = run({"bake", cage, "-o", path("x.vdb"), "--resolution", "20", "--max-iterations", "1", "--allow-inexact"});
  EXPECT_EQ(ok.exitCode, 0) << ok.describe();
  EXPECT_NE(ok.err.find("did not converge"), std::string::npos) << ok.err;
  EXPECT_TRUE(fileExists(path("x.vdb")));
}

TEST_F(CliBake, UsageErrors) {
  const std::string cage = cubeCage();
  expectError(run({"bake", cage, "-o", path("x.obj")}), 64, "x.obj", {".vdb"});
  expectError(run({"bake", cage, "-o", path("x.vdb"), "--resolution", "2"}), 64, "--resolution", {"must be in"});
  expectError(run({"bake", cage, "-o", path("x.vdb"), "--tolerance", "0"}), 64, "--tolerance", {"must be in"});
  expectError(run({"bake", cage, "-o", path("x.vdb"), "--max-memory", "lots"}), 64, "--max-memory", {});
}

TEST_F(CliBake, BadCagesAndOutputsLeaveNoFile) {
  TestMesh open = unitCube();
  open.faces.pop_back();
  expectError(run({"bake", input("open.obj", open.obj()), "-o", path("x.vdb")}), 65, "open.obj", {});
  expectError(run({"bake", input("inward.obj", flipped(unitCube()).obj()), "-o", path("x.vdb")}), 65, "inward.obj", {});
  expectError(run({"bake", path("missing.obj"), "-o", path("x.vdb")}), 66, "missing.obj", {});
  const std::string cage = cubeCage();
  expectError(run({"bake", cage, "-o", path("no/such/dir/x.vdb")}), 73, "x.vdb", {});
  // /proc passes access(W_OK) for root but refuses any new file: found before the bake runs.
  expectError(run({"bake", cage, "-o", "/proc/cagebake-test.vdb"}), 73, "/proc/cagebake-test.vdb", {"cannot write"});
  expectError(run({"bake", cage, "-o", cage + ".vdb", "--resolution", "8", "--max-memory", "1K"}), 69, "cube.obj", {});
}

// A valid cage thinner than a voxel everywhere (a unit square 1e-10 thick) has no sample
// inside: the bake is refused (bind and verify could never use it) and nothing is written.
TEST_F(CliBake, CageWithNoInsideSampleIsRefused) {
  TestMesh plate = unitCube();
  for (auto& p : plate.vertices) p[2] *= 1e-10;
  const std::string cage = input("plate.obj", plate.obj());
  const RunResult r = run({"bake", cage, "-o", path("plate.vdb"), "--resolution", "32"});
  expectError(r, 65, "plate.obj", {"no grid sample lies inside the cage at resolution 32", "thinner than a voxel"});
  EXPECT_NE(r.err.find("hint: raise the resolution (--resolution)"), std::string::npos) << r.err;
}

// A write that fails part way (here a file-size limit, as a full disk would) must not leave a
// truncated bake behind an exit status of 0: io::File::write does not check its stream.
TEST_F(CliBake, FailedWriteExitsCannotCreateAndLeavesNoFile) {
  const std::string cage = cubeCage();
  // 64 KiB: a bake of the cube at 16 is ~350 KB.
  const RunResult r = run({"bake", cage, "-o", path("x.vdb"), "--resolution", "16"}, {}, {RLIMIT_FSIZE, 64 * 1024});
  expectError(r, 73, "x.vdb", {"cannot write the bake"});
}

// A cage whose voxels would be smaller than OpenVDB's transform allows (h^3 >= 3e-15).
TEST_F(CliBake, RefusesACageTooSmallForOpenVdbsTransform) {
  const std::string cage = input("tiny.obj", scaled(unitCube(), 1e-4).obj());
  expectError(run({"bake", cage, "-o", path("x.vdb"), "--resolution", "16"}), 65, "tiny.obj", {"below OpenVDB's smallest"});
  const RunResult ok = run({"bake", cage, "-o", path("x.vdb"), "--resolution", "6", "--quiet"});  // h = 1.7e-5
  EXPECT_EQ(ok.exitCode, 0) << ok.describe();
}

// The four real cages at a small resolution: the defining properties from the bake's own
// a-posteriori figures (double solution, every interior sample).
TEST_F(CliBake, BakesTheQmvcCages) {
  const std::string qmvc = std::string(sharedDataDir()) + "/qmvc";
  for (const char* name : {"Ogre", "ManHead", "SpikyBox", "WireSphere"}) {
    const std::string cage = qmvc + "/" + name + "_Cage.obj";
    if (!fileExists(cage)) GTEST_SKIP() << "shared test data not found: " << cage;
    const double diagonal = diagonalOf(parseObjVertices(readFile(cage)));
    const RunResult r = run({"bake", cage, "-o", path(std::string(name) + ".vdb"), "--resolution", "40", "--json"});
    ASSERT_EQ(r.exitCode, 0) << name << ": " << r.describe();
    const auto s = nlohmann::json::parse(r.out)["solver"];
    EXPECT_LE(s["max_unity_error"].get<double>(), 1e-6) << name;
    EXPECT_LE(s["max_linear_error"].get<double>(), 1e-5 * diagonal) << name;
    EXPECT_EQ(s["voxels"]["band_unresolved"], 0) << name;
    EXPECT_EQ(s["repaired_segments"], 0) << name;
    EXPECT_LE(s["iterations_max"].get<int>(), 30) << name;
  }
}

// --edge-dihedral, --edge-radius and --edge-budget reach the patch (docs/cli.md "bake"): a
// threshold above the L prism's 270 degrees finds no edge, a zero budget skips the patch as over
// budget, a wider radius (with a budget that admits it) refines more; bad values are usage errors naming the option.
TEST_F(CliBake, EdgeRefinementOptionsReachThePatch) {
  const std::string cage = input("l.obj", lPrismMesh().obj());
  const auto bake = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {"bake", cage, "-o", path(name + ".vdb"), "--resolution", "32", "--json", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return r.exitCode == 0 ? nlohmann::json::parse(r.out)["solver"]["refined"] : nlohmann::json();
  };
  const auto standard = bake("default", {});
  const auto steep = bake("steep", {"--edge-dihedral", "280"});
  const auto none = bake("none", {"--edge-budget", "0"});
  const auto wide = bake("wide", {"--edge-radius", "8", "--edge-budget", "8"});  // over the default budget at 32
  ASSERT_GT(standard["unknowns"].get<long>(), 0);
  EXPECT_EQ(steep["unknowns"], 0);
  EXPECT_EQ(steep["over_budget"], false);
  EXPECT_EQ(none["unknowns"], 0);
  EXPECT_EQ(none["over_budget"], true);
  EXPECT_EQ(wide["over_budget"], false);
  EXPECT_GT(wide["unknowns"].get<long>(), standard["unknowns"].get<long>());
  for (const auto& [flag, value] : std::vector<std::pair<std::string, std::string>>{
           {"--edge-dihedral", "180"}, {"--edge-dihedral", "360"}, {"--edge-radius", "2"}, {"--edge-budget", "-1"}}) {
    const RunResult bad = run({"bake", cage, "-o", path("bad.vdb"), "--resolution", "32", flag, value});
    EXPECT_EQ(bad.exitCode, 64) << flag << " " << value << ": " << bad.describe();
    EXPECT_NE(bad.err.find(flag), std::string::npos) << bad.err;
    EXPECT_FALSE(std::filesystem::exists(path("bad.vdb")));
  }
}

// The same options reach the adaptive bake's patch and grading (docs/cli.md "bake"): on the L
// prism at 32, 3 levels, made adaptive by --uniform-coverage 2, the default and an explicit
// --edge-dihedral 210 write the same bytes; 280 (above the edge's 270 degrees) finds no edge, so
// no patch and another file; a smaller radius refines fewer fine unknowns; a zero budget skips
// the patch as over budget.
TEST_F(CliBake, EdgeRefinementOptionsReachTheAdaptivePatch) {
  const std::string cage = input("l.obj", lPrismMesh().obj());
  const auto bake = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {"bake", cage, "-o", path(name + ".vdb"), "--resolution", "32", "--levels", "3",
                                     "--uniform-coverage", "2", "--json", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return r.exitCode == 0 ? nlohmann::json::parse(r.out)["solver"] : nlohmann::json();
  };
  const auto standard = bake("default", {});
  const auto explicitDefault = bake("explicit", {"--edge-dihedral", "210"});
  const auto steep = bake("steep", {"--edge-dihedral", "280"});
  const auto narrow = bake("narrow", {"--edge-radius", "4"});
  const auto none = bake("none", {"--edge-budget", "0"});
  ASSERT_TRUE(standard.contains("adaptive")) << "the L prism at 32 must be baked adaptively for this test";
  ASSERT_TRUE(standard["adaptive"].contains("patch"));
  const long fine = standard["adaptive"]["patch"]["fine_unknowns"].get<long>();
  ASSERT_GT(fine, 0);
  EXPECT_TRUE(readFile(path("default.vdb")) == readFile(path("explicit.vdb")));
  EXPECT_EQ(explicitDefault["adaptive"]["patch"], standard["adaptive"]["patch"]);
  EXPECT_FALSE(steep["adaptive"].contains("patch"));
  EXPECT_EQ(steep["refined"]["unknowns"], 0);
  EXPECT_EQ(steep["refined"]["over_budget"], false);
  EXPECT_FALSE(readFile(path("default.vdb")) == readFile(path("steep.vdb")));
  ASSERT_TRUE(narrow["adaptive"].contains("patch"));
  EXPECT_GT(narrow["adaptive"]["patch"]["fine_unknowns"].get<long>(), 0);
  EXPECT_LT(narrow["adaptive"]["patch"]["fine_unknowns"].get<long>(), fine);
  EXPECT_FALSE(none["adaptive"].contains("patch"));
  EXPECT_EQ(none["refined"]["over_budget"], true);
}

}  // namespace
}  // namespace cagebake_cli_test
