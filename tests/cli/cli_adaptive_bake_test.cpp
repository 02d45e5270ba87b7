// `cagebake bake --levels L` (adaptive, version 2) end to end on the unit cube at resolution 40:
// the file opens with its levels, bind's weights keep the partition of unity and linear
// precision, they agree with the uniform bake at the same resolution, the file is the same for
// any thread count, and --levels 1 is the uniform bake.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cagebake/grids/weights_file.h"
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

constexpr int kResolution = 40;  // voxel 0.025; band 4 leaves a 32^3 core for levels 1 and 2
// Measured max |w_adaptive - w_uniform| at 400 points (docs/harmonic.md "Adaptive bake"), x2.
constexpr double kAdaptiveVsUniform = 5e-3;  // measured 2.49e-3

class CliAdaptiveBake : public CliTest {
 protected:
  std::string bake(const std::string& name, const std::vector<std::string>& extra) {
    const std::string out = path(name);
    std::vector<std::string> args = {"bake", cubeCage(), "-o", out, "--resolution", std::to_string(kResolution), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return out;
  }
  // Dense weights (points x 8) of `points` bound to `file`.
  std::vector<std::vector<double>> bind(const std::string& file, const std::vector<Point>& points, const std::string& tag) {
    const std::string model = input(tag + ".xyz", xyzText(points));
    const RunResult r = run({"bind", file, model, "-o", path(tag + ".cbw"), "--quiet"});
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    const cagebake::BoundWeights w = cagebake::readWeightsFile(path(tag + ".cbw"));
    std::vector<std::vector<double>> dense(points.size(), std::vector<double>(8, 0.0));
    for (std::size_t p = 0; p < points.size() && p < w.vertexWeights.rows(); ++p)
      for (auto k = w.vertexWeights.offsets[p]; k < w.vertexWeights.offsets[p + 1]; ++k)
        dense[p][w.vertexWeights.columns[k]] = w.vertexWeights.values[k];
    return dense;
  }
  // Quasi-random points in [lo, 1 - lo]^3 (deterministic).
  static std::vector<Point> points(double lo, int n) {
    std::vector<Point> out;
    for (int i = 0; i < n; ++i) {
      const double t[3] = {std::fmod(0.5 + i * 0.6180339887, 1.0), std::fmod(0.5 + i * 0.4142135623, 1.0),
                           std::fmod(0.5 + i * 0.7320508075, 1.0)};
      out.push_back({lo + t[0] * (1 - 2 * lo), lo + t[1] * (1 - 2 * lo), lo + t[2] * (1 - 2 * lo)});
    }
    return out;
  }
};

TEST_F(CliAdaptiveBake, OpensWithLevelsAndBindsWithTheBakesGuarantees) {
  const std::string file = bake("a3.vdb", kCubeThreeLevels);
  const RunResult info = run({"info", file, "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  const nlohmann::json j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["format_version"], 2);
  ASSERT_EQ(j["levels"], 3);
  // The cube's core is coarse: every level stores nodes and leaves.
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(j["level_samples"][k]["samples"].get<long>(), 0) << "level " << k;
    EXPECT_GT(j["level_samples"][k]["leaf_cells"].get<long>(), 0) << "level " << k;
  }
  // Everywhere inside (from half a voxel off the faces), across the level interfaces.
  const std::vector<Point> pts = points(0.0125, 400);
  const auto w = bind(file, pts, "in");
  // Linear precision against the cube's own vertices (unitCube(), the cage baked).
  const std::vector<Point> vertices = unitCube().vertices;
  ASSERT_EQ(vertices.size(), 8u);
  double unity = 0.0, linear = 0.0, minWeight = 1.0;
  for (std::size_t p = 0; p < pts.size(); ++p) {
    double s = 0.0, x[3] = {0, 0, 0};
    for (int v = 0; v < 8; ++v) {
      s += w[p][v];
      for (int k = 0; k < 3; ++k) x[k] += w[p][v] * vertices[std::size_t(v)][k];
      minWeight = std::min(minWeight, w[p][v]);
    }
    unity = std::max(unity, std::fabs(s - 1.0));
    linear = std::max(linear, std::sqrt((x[0] - pts[p][0]) * (x[0] - pts[p][0]) + (x[1] - pts[p][1]) * (x[1] - pts[p][1]) +
                                        (x[2] - pts[p][2]) * (x[2] - pts[p][2])));
  }
  EXPECT_LE(unity, 1e-6);
  EXPECT_LE(linear, 1e-5 * std::sqrt(3.0));
  // Away from the surface (>= 2 voxels) no weight is negative beyond float rounding.
  const auto deep = bind(file, points(0.05, 200), "deep");
  for (const auto& row : deep)
    for (double x : row) EXPECT_GE(x, -1e-7);
  std::printf("adaptive cube %d, 3 levels: max |sum w - 1| %.3g, linear %.3g, min w %.3g\n", kResolution, unity, linear,
              minWeight);
}

// The composite solution against the uniform one at the same finest voxel: coarser cells in the
// core change the discretisation error (O(h_l^2) there), so the weights differ by about the
// uniform bake's own error at the coarse spacing; the bound is the measured difference with a
// 2x margin (docs/harmonic.md "Adaptive bake").
TEST_F(CliAdaptiveBake, AgreesWithTheUniformBake) {
  const std::string adaptive = bake("a3.vdb", kCubeThreeLevels);
  const std::string uniform = bake("u.vdb", {"--levels", "1"});
  const std::vector<Point> pts = points(0.0125, 400);
  const auto wa = bind(adaptive, pts, "a"), wu = bind(uniform, pts, "u");
  double worst = 0.0;
  for (std::size_t p = 0; p < pts.size(); ++p)
    for (int v = 0; v < 8; ++v) worst = std::max(worst, std::fabs(wa[p][v] - wu[p][v]));
  std::printf("adaptive (3 levels) vs uniform at %d: max |w_a - w_u| = %.3g\n", kResolution, worst);
  EXPECT_LE(worst, kAdaptiveVsUniform);
}

TEST_F(CliAdaptiveBake, SameFileForAnyThreadCount) {
  const std::string one = bake("t1.vdb", withArgs(kCubeThreeLevels, {"--threads", "1"}));
  const std::string two = bake("t2.vdb", withArgs(kCubeThreeLevels, {"--threads", "2"}));
  EXPECT_TRUE(readFile(one) == readFile(two)) << "the files differ";
}

// --levels 1 is the uniform bake (version 1). The default bake is adaptive, but the cube at 40
// with the default layout is level 0 over > 90% of its cells, so it is baked uniformly: the same
// bytes (bitwise against today's uniform bake: scripts/bitwise_regression.sh with --levels 1).
TEST_F(CliAdaptiveBake, LevelsOneIsTheUniformBake) {
  const std::string plain = bake("plain.vdb", {});
  const std::string one = bake("one.vdb", {"--levels", "1"});
  EXPECT_TRUE(readFile(plain) == readFile(one)) << "the files differ";
  const RunResult info = run({"info", one, "--json"});
  EXPECT_EQ(nlohmann::json::parse(info.out)["format_version"], 1);
}

// A slab 4 voxels thick: the band covers it all, the layout has one level, and the adaptive bake
// is the uniform one (version 1, the same bytes): the composite solve would only be slower.
TEST_F(CliAdaptiveBake, ThinCageIsBakedUniformly) {
  TestMesh slab = unitCube();
  for (Point& v : slab.vertices) v[2] *= 0.1;
  const std::string cage = input("slab.obj", slab.obj());
  const std::string adaptive = path("slab_a.vdb"), uniform = path("slab_u.vdb");
  const RunResult a = run({"bake", cage, "-o", adaptive, "--resolution", "40", "--levels", "4"});
  const RunResult u = run({"bake", cage, "-o", uniform, "--resolution", "40", "--levels", "1", "--quiet"});
  ASSERT_EQ(a.exitCode, 0) << a.describe();
  ASSERT_EQ(u.exitCode, 0) << u.describe();
  EXPECT_NE(a.out.find("baked uniformly (version 1)"), std::string::npos) << a.out;
  EXPECT_TRUE(readFile(adaptive) == readFile(uniform)) << "the files differ";
  // Above 1: never routed, a version-2 file.
  const RunResult forced = run({"bake", cage, "-o", path("slab_f.vdb"), "--resolution", "40", "--levels", "4",
                                "--uniform-coverage", "2", "--quiet"});
  ASSERT_EQ(forced.exitCode, 0) << forced.describe();
  EXPECT_EQ(nlohmann::json::parse(run({"info", path("slab_f.vdb"), "--json"}).out)["format_version"], 2);
}

TEST_F(CliAdaptiveBake, BadLevelsOrBandIsAUsageError) {
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "0"}), 64, "--levels", {"must be in [1, 16]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--band", "1"}), 64, "--band",
              {"must be in [2, 64]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--level-width", "-1"}), 64, "--level-width",
              {"must be in [0, 64]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--grade", "0"}), 64, "--grade",
              {"must be in (0, 1024]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--band-diagonal", "0.6"}), 64,
              "--band-diagonal", {"must be in [0, 0.5]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--level-growth", "-1"}), 64,
              "--level-growth", {"must be in [0, 64]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--edge-grade", "-1"}), 64, "--edge-grade",
              {"must be in [0, 1024]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--align-edges", "1"}), 64, "--align-edges",
              {"must be in [0, 1)"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--thin-cells", "-1"}), 64, "--thin-cells",
              {"must be in [0, 64]"});
  expectError(run({"bake", cubeCage(), "-o", path("x.vdb"), "--levels", "3", "--thin-cells", "65"}), 64, "--thin-cells",
              {"must be in [0, 64]"});
  EXPECT_FALSE(fileExists(path("x.vdb")));
}

// --align-edges F shifts the grid (by at most half a voxel per axis) so that the L prism's
// re-entrant edge x = y = 1 (along z) falls F of a voxel above a sample row in x and y; z, with no
// re-entrant edge across it, keeps the centred placement. The shifted file verifies.
TEST_F(CliAdaptiveBake, AlignEdgesShiftsTheGridAcrossReentrantEdges) {
  const std::string cage = input("l.obj", R"(v 0 0 0
v 2 0 0
v 2 1 0
v 1 1 0
v 1 2 0
v 0 2 0
v 0 0 0.8
v 2 0 0.8
v 2 1 0.8
v 1 1 0.8
v 1 2 0.8
v 0 2 0.8
f 1 3 2
f 7 8 9
f 1 4 3
f 7 9 10
f 6 4 1
f 12 7 10
f 4 6 5
f 10 11 12
f 1 2 8
f 1 8 7
f 2 3 9
f 2 9 8
f 3 4 10
f 3 10 9
f 4 5 11
f 4 11 10
f 5 6 12
f 5 12 11
f 6 1 7
f 6 7 12
)");
  auto origin = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"bake", cage, "-o", path(out), "--resolution", "24", "--levels", "3",
                                     "--uniform-coverage", "2", "--json", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    const nlohmann::json j = nlohmann::json::parse(r.out);
    const double h = j["voxel_size"].get<double>();
    const nlohmann::json& adaptive = j["solver"]["adaptive"];
    if (adaptive.contains("origin")) return std::make_pair(adaptive["origin"].get<std::vector<double>>(), h);
    // Not aligned: makeBakeDomain's placement, centred on the box (0, 0, 0)-(2, 2, 0.8).
    std::vector<double> o(3);
    const double centre[3] = {1.0, 1.0, 0.4};
    for (int a = 0; a < 3; ++a) o[std::size_t(a)] = centre[a] - 0.5 * (j["dims"][a].get<double>() - 1.0) * h;
    return std::make_pair(o, h);
  };
  const auto [plain, h] = origin("plain.vdb", {});
  const auto [aligned, h2] = origin("aligned.vdb", {"--align-edges", "0.25"});
  ASSERT_EQ(h, h2);
  for (int a = 0; a < 2; ++a) {
    const double g = (1.0 - aligned[std::size_t(a)]) / h;
    EXPECT_NEAR(g - std::floor(g), 0.25, 1.0 / 64 + 1e-9) << "axis " << a;
    EXPECT_LE(std::fabs(aligned[std::size_t(a)] - plain[std::size_t(a)]), 0.5 * h + 1e-12) << "axis " << a;
  }
  EXPECT_NEAR(aligned[2], plain[2], 1e-12);
  const RunResult v = run({"verify", path("aligned.vdb"), "--quiet"});
  EXPECT_EQ(v.exitCode, 0) << v.describe();
}

// --thin-cells K reaches the layout (adaptive_layout.h rule (f)); the layout without the edge
// grading (kCubeThreeLevels), which has a level 2 at 40: the unit cube at 40 is ~37 fine
// cells thick along every axis, so K = 10 (level 2 only on chords >= 40) leaves no level-2 leaf,
// while K = 3 (>= 12) keeps exactly the layout without the rule; the JSON records K only when used.
TEST_F(CliAdaptiveBake, ThinCellsKeepsCoarseLevelsOutOfThinParts) {
  auto leaves = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = withArgs({"bake", cubeCage(), "-o", path(out), "--resolution", "40",
                                              "--uniform-coverage", "2", "--json", "--quiet"},
                                             kCubeThreeLevels);
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    const nlohmann::json a = nlohmann::json::parse(r.out)["solver"]["adaptive"];
    return std::make_pair(a["leaves_per_level"].get<std::vector<std::int64_t>>(), a.value("thin_cells", -1));
  };
  const auto [plain, k0] = leaves("plain.vdb", {});
  const auto [thick, k3] = leaves("k3.vdb", {"--thin-cells", "3"});
  const auto [thin, k10] = leaves("k10.vdb", {"--thin-cells", "10"});
  ASSERT_EQ(plain.size(), 3u);
  EXPECT_GT(plain[2], 0) << "no level-2 leaf without the rule: the test would not see it";
  EXPECT_EQ(thick, plain);
  EXPECT_EQ(thin[2], 0);
  EXPECT_GT(thin[0] + thin[1], plain[0] + plain[1]);
  EXPECT_EQ(k0, -1);
  EXPECT_EQ(k3, 3);
  EXPECT_EQ(k10, 10);
  const RunResult v = run({"verify", path("k10.vdb"), "--quiet"});
  EXPECT_EQ(v.exitCode, 0) << v.describe();
}

// Over --max-memory: exit 69 with the estimate, no file; first the dense voxelisation's check,
// then (after the plan) the solver's and the buffers' (the cube at 40 needs ~88 MiB in all).
TEST_F(CliAdaptiveBake, OverTheMemoryLimitIsRefused) {
  const std::string out = path("m.vdb");
  const std::vector<std::string> base =
      withArgs(withArgs({"bake", cubeCage(), "-o", out, "--resolution", "40"}, kCubeThreeLevels), {"--max-memory"});
  std::vector<std::string> a = base, b = base;
  a.push_back("20M");
  b.push_back("60M");
  expectError(run(a), 69, cubeCage(), {"for its voxelisation alone", "over the limit of 20.0 MiB"});
  expectError(run(b), 69, cubeCage(), {"even solving one cage vertex at a time", "over the limit of 60.0 MiB"});
  EXPECT_FALSE(fileExists(out));
}

// The estimate from the layout refuses a bake before its composite system is allocated: the
// cube at 128 (3 levels, without the edge grading) needs ~286 MiB by its layout, ~426 MiB by the plan's estimate, and
// its plan alone does not fit in a 400 MB address space. At --max-memory 200M it is refused by
// the layout (exit 69, with a resolution that would fit) inside that address space; at 300M the
// layout passes and the plan runs out of it (so the refusal above came before the plan).
TEST_F(CliAdaptiveBake, OverTheLimitByItsLayoutIsRefusedBeforeThePlan) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan reserves terabytes of address space";
#endif
  const std::string out = path("m.vdb"), cage = cubeCage();
  auto bake = [&](const char* limit) {
    return run(withArgs({"bake", cage, "-o", out, "--resolution", "128", "--threads", "2", "--max-memory", limit},
                        kCubeThreeLevels),
               {}, {RLIMIT_AS, rlim_t(400) << 20});
  };
  const RunResult refused = bake("200M");
  expectError(refused, 69, cage,
              {"from its layout", "even solving one cage vertex at a time, over the limit of 200.0 MiB", "would fit"});
  EXPECT_FALSE(fileExists(out));
  // The resolution it names is smaller (a multiple of 16: the unknowns grow like N^2).
  const std::size_t at = refused.err.find("about resolution ");
  ASSERT_NE(at, std::string::npos) << refused.err;
  const int fits = std::stoi(refused.err.substr(at + 17));
  EXPECT_TRUE(fits >= 16 && fits < 128 && fits % 16 == 0) << refused.err;
  const RunResult planned = bake("300M");
  EXPECT_EQ(planned.exitCode, 69) << planned.describe();
  EXPECT_EQ(splitLines(planned.err).front(), "cagebake: error: out of memory") << planned.err;
  EXPECT_FALSE(fileExists(out));
}

}  // namespace
}  // namespace cagebake_cli_test
