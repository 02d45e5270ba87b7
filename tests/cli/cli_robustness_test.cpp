// Robustness (docs/robustness.md): directories given as inputs, coordinates that overflow or
// leave the supported range, non-finite option values, address-space and file-size limits,
// interrupted and failed report writes.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

std::string scaledPoints(double s) {
  std::vector<Point> points = insideCubePoints();
  for (Point& p : points)
    for (double& c : p) c *= s;
  return xyzText(points);
}

class CliRobustness : public CliTest {};

TEST_F(CliRobustness, ADirectoryAsAnInputIsNoInput) {
  const std::string cage = cubeCage(), model = insideModel(), weights = boundWeights();
  for (const char* ext : {"obj", "off", "xyz", "stl", "ply", "om", "vdb", "cbw"}) {
    const std::string d = path(std::string("dir.") + ext);
    ASSERT_EQ(mkdir(d.c_str(), 0755), 0);
    expectError(run({"info", d}), 66, d, {"cannot open: Is a directory"});
    if (std::string(ext) == "cbw") {
      expectError(run({"deform", d, cage, "-o", path("out.obj")}), 66, d, {"cannot open: Is a directory"});
      expectError(run({"verify", d}), 66, d, {"cannot open: Is a directory"});
    } else if (std::string(ext) == "vdb") {
      expectError(run({"bind", d, model, "-o", path("out.cbw")}), 66, d, {"cannot open: Is a directory"});
      expectError(run({"verify", d}), 66, d, {"cannot open: Is a directory"});
    } else {
      if (std::string(ext) != "xyz")
        expectError(run({"bind", d, model, "-o", path("out.cbw"), "--method", "mvc"}), 66, d, {"cannot open: Is a directory"});
      expectError(run({"bind", cage, d, "-o", path("out.cbw"), "--method", "mvc"}), 66, d, {"cannot open: Is a directory"});
      expectError(run({"deform", weights, d, "-o", path("out.obj")}), 66, d, {"cannot open: Is a directory"});
    }
  }
}

TEST_F(CliRobustness, PlyCoordinateOverflowingFloatIsNonFinite) {
  const std::string cage = cubeCage();
  for (const char* type : {"float", "double"}) {
    const std::string header = std::string("ply\nformat ascii 1.0\nelement vertex 2\nproperty ") + type + " x\nproperty " +
                               type + " y\nproperty " + type + " z\nend_header\n";
    const std::string model = input(std::string("ovf_") + type + ".ply", header + "0.5 0.5 0.5\n1 1e39 1\n");
    expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model,
                {"vertex 1 has a non-finite coordinate"});
  }
  const std::string withFaces = input("ovf_cage.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                      "property float z\nelement face 4\nproperty list uchar int vertex_indices\n"
                                      "end_header\n0 0 0\n1 0 0\n0 1e39 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expectError(run({"info", withFaces}), 65, withFaces, {"vertex 2 has a non-finite coordinate"});
  const std::string stl = input("ovf.stl",
                                "solid t\nfacet normal 0 0 0\nouter loop\nvertex 1e39 0 0\nvertex 0 1 0\nvertex 0 0 1\n"
                                "endloop\nendfacet\nendsolid t\n");
  expectError(run({"info", stl}), 65, stl, {"non-finite coordinate"});
}

TEST_F(CliRobustness, VerifyRefusesNonFiniteAndNegativeThresholds) {
  const std::string weights = boundWeights();
  for (const std::vector<std::string>& option :
       {std::vector<std::string>{"--max-unity-error", "nan"}, {"--max-unity-error", "-1"}, {"--max-linear-error", "inf"}}) {
    const RunResult r = run({"verify", weights, option[0], option[1]});
    EXPECT_EQ(r.exitCode, 64) << r.describe();
    EXPECT_NE(r.err.find("cagebake: error: " + option[0] + ": must be a finite number"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty());
  }
  const std::string cage = cubeCage(), bake = path("cube.vdb");
  ASSERT_EQ(run({"bake", cage, "-o", bake, "--resolution", "8", "--quiet"}).exitCode, 0);
  const std::string model = insideModel();
  for (const std::vector<std::string>& option :
       {std::vector<std::string>{"--min-weight", "nan"}, {"--max-weight", "inf"}, {"--max-residual", "-1"},
        {"--max-outside-fraction", "nan", "--model", model}, {"--max-weight-difference", "nan", "--against", bake}}) {
    std::vector<std::string> args = {"verify", bake};
    args.insert(args.end(), option.begin(), option.end());
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 64) << r.describe();
    EXPECT_NE(r.err.find(option[0] + ": must be a finite number"), std::string::npos) << r.err;
  }
  EXPECT_EQ(run({"bind", bake, model, "-o", path("h.cbw"), "--max-influences", "-1"}).exitCode, 64);
}

TEST_F(CliRobustness, TightAddressSpaceIsOutOfMemoryNeverACrash) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "ASan reserves terabytes of address space";
#endif
  const std::string cage = cubeCage(), model = insideModel();
  const std::vector<std::vector<std::string>> commands = {
      {"--version"}, {"info", cage}, {"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"},
      {"bake", cage, "-o", path("b.vdb"), "--resolution", "16", "--quiet"}};
  for (rlim_t kib = 60000; kib <= 200000; kib += 10000)
    for (const auto& args : commands) {
      const RunResult r = runCagebake(args, {}, {RLIMIT_AS, kib * 1024});
      EXPECT_FALSE(r.signaled) << kib << " KiB: " << r.describe();
      if (r.exitCode == 127) continue;  // the loader could not map a library: not ours to report
      EXPECT_TRUE(r.exitCode == 0 || r.exitCode == 69) << kib << " KiB: " << r.describe();
      if (r.exitCode == 69) {
        EXPECT_EQ(splitLines(r.err).front(), "cagebake: error: out of memory") << r.err;
      }
    }
}

TEST_F(CliRobustness, CageSizeOutsideTheSupportedRangeIsRefused) {
  const std::string model = insideModel();
  for (double s : {1e-40, 1e-100}) {
    const std::string cage = input("small.obj", scaled(unitCube(), s).obj());
    expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "green"}), 65, cage,
                {"bounding-box diagonal", "outside the supported range [1e-30, 1e30]"});
  }
  const std::string huge = input("huge.obj", scaled(unitCube(), 1e80).obj());
  expectError(run({"bind", huge, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, huge,
              {"outside the supported range [-1e30, 1e30]"});
  // The ends of the range work, with accurate weights.
  for (double s : {1e-30, 5e29}) {
    const std::string cage = input("edge.obj", scaled(unitCube(), s).obj()), points = input("edge.xyz", scaledPoints(s));
    for (const char* method : {"mvc", "green"}) {
      const RunResult r = run({"bind", cage, points, "-o", path("w.cbw"), "--method", method, "--quiet"});
      EXPECT_EQ(r.exitCode, 0) << s << " " << method << " " << r.describe();
      EXPECT_EQ(run({"verify", path("w.cbw"), "--quiet"}).exitCode, 0) << s << " " << method;
    }
  }
}

TEST_F(CliRobustness, ModelPointsFarFromTheCageAreBadInput) {
  const std::string cage = cubeCage();
  const std::string beyond = input("beyond.xyz", "0.5 0.5 0.5\n1e35 0 0\n");
  expectError(run({"bind", cage, beyond, "-o", path("w.cbw"), "--method", "mvc"}), 65, beyond,
              {"vertex 1 has a coordinate outside the supported range"});
  const std::string far = input("far.xyz", "0.5 0.5 0.5\n1e20 1e20 1e20\n");
  expectError(run({"bind", cage, far, "-o", path("w.cbw"), "--method", "mvc"}), 65, far,
              {"model point 1", "cage diagonals from the cage's centre", "mean value coordinates lose precision"});
  // The reach (the cube's diagonal is 1.73): 1e3 diagonals for mean value, 1e8 for Green;
  // refused just beyond, bound accurately within.
  const struct {
    const char* method;
    const char* within;
    const char* beyond;
    const char* phrase;
  } reach[] = {{"mvc", "1700", "1800", "mean value coordinates lose precision beyond 1000"},
               {"green", "1.7e8", "1.8e8", "Green coordinates lose precision beyond 1e+08"}};
  for (const auto& c : reach) {
    const std::string beyondReach = input("beyond_reach.xyz", std::string("0.5 0.5 0.5\n") + c.beyond + " 0.5 0.5\n");
    expectError(run({"bind", cage, beyondReach, "-o", path("w.cbw"), "--method", c.method}), 65, beyondReach,
                {"model point 1", c.phrase});
    const std::string withinReach = input("within_reach.xyz", std::string("0.5 0.5 0.5\n") + c.within + " 0.5 0.5\n");
    const RunResult r = run({"bind", cage, withinReach, "-o", path("w.cbw"), "--method", c.method, "--json", "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    const nlohmann::json j = nlohmann::json::parse(r.out);
    // Measured: mean value 4.2e-9 x diagonal at 980 diagonals; Green unity 7.4e-10 at 1e8.
    EXPECT_LE(j.at("max_linear_error_relative").get<double>(), 1e-6) << c.method;
    EXPECT_LE(j.at("max_unity_error").get<double>(), 1e-8) << c.method;
  }
}

TEST_F(CliRobustness, FailedOrInterruptedReportLeavesNoDirectory) {
  const std::string cage = cubeCage(), bake = path("cube.vdb");
  ASSERT_EQ(run({"bake", cage, "-o", bake, "--resolution", "8", "--quiet"}).exitCode, 0);
  // A write that fails (file-size limit: EFBIG, as on a full disk): exit 73, no success line.
  RunResult r = run({"verify", bake, "--json", path("r.json")}, {}, {RLIMIT_FSIZE, 64});
  EXPECT_EQ(r.exitCode, 73) << r.describe();
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(fileExists(path("r.json")));
  r = run({"verify", bake, "--report", path("report")}, {}, {RLIMIT_FSIZE, 64});
  EXPECT_EQ(r.exitCode, 73) << r.describe();
  EXPECT_FALSE(fileExists(path("report")));
  // An interrupt while the first picture waits for its rename.
  const pid_t pid = startPausedBeforeCommit({"verify", bake, "--report", path("report")}, "report/.");
  ASSERT_GT(pid, 0);
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << "status " << status;
  EXPECT_FALSE(fileExists(path("report")));
}

}  // namespace
}  // namespace cagebake_cli_test
