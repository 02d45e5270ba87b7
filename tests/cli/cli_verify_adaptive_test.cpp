// `cagebake verify` on version-2 (adaptive) bakes (docs/verify.md "Adaptive bakes"): a sound
// bake made with `bake --levels 3` passes every check at every level, across the level
// interfaces and through the runtime's sampling; planted defects in a coarse level, in the fine
// level and at an interface fail with exit 1, each located; --model and --against read the levels.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <map>

#include "cli_verify_bake_fixture.h"

namespace cagebake_cli_test {
namespace {

class CliVerifyAdaptive : public CliVerifyBake {
 protected:
  // The unit cube at 40 with 3 levels: a 4-voxel fine band around a coarse core (levels 1 and
  // 2 both store nodes; ~1 s). Explicit --levels and layout (kCubeThreeLevels), whatever the
  // default bake is.
  std::string adaptiveCube(const std::string& name = "cube3") {
    return bake(name, 40, unitCube(), kCubeThreeLevels);
  }
  static std::map<std::string, nlohmann::json> checksByKey(const nlohmann::json& j) {
    std::map<std::string, nlohmann::json> out;
    for (const auto& c : j["checks"]) out[c["key"].get<std::string>()] = c;
    return out;
  }
  static std::string at(const std::array<int, 3>& s) {
    return "at sample (" + std::to_string(s[0]) + ", " + std::to_string(s[1]) + ", " + std::to_string(s[2]) + ")";
  }
};

TEST_F(CliVerifyAdaptive, SoundBakePassesEveryCheckAtEveryLevel) {
  const std::string b = adaptiveCube();
  const RunResult r = run({"verify", b, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format_version"], 2);
  ASSERT_EQ(j["levels"].size(), 3u);
  for (const auto& level : j["levels"]) {  // the Properties bar at every stored sample of every level
    EXPECT_GT(level["interior_samples"].get<long>(), 0) << level.dump();
    EXPECT_LE(level["max_unity_error"].get<double>(), 1e-6) << level.dump();
    EXPECT_LE(level["max_linear_error_relative"].get<double>(), 1e-5) << level.dump();
    EXPECT_GE(level["min_weight"].get<double>(), -1e-7) << level.dump();
  }
  // Both kinds of interface node exist and agree with the coarse field to float storage.
  const auto& in = j["interfaces"];
  EXPECT_GT(in["coincident_nodes"].get<long>(), 0);
  EXPECT_GT(in["hanging_nodes"].get<long>(), 0);
  EXPECT_LE(in["max_jump"].get<double>(), 2.4e-7);  // measured 4.5e-8; a few float ulps of 1
  const auto& p = j["runtime_probes"];
  EXPECT_GT(p["interface_pairs_across_levels"].get<long>(), 1000);
  EXPECT_LE(p["max_interface_jump"].get<double>(), 2.4e-7);
  EXPECT_EQ(p["points_outside"], 0);
  EXPECT_EQ(p["points_without_data"], 0);
  const auto checks = checksByKey(j);
  for (const char* key : {"partition_of_unity", "linear_precision", "min_weight", "interface_continuity",
                          "runtime_interface_continuity", "runtime_partition_of_unity", "runtime_linear_precision",
                          "runtime_raw_partition_of_unity", "runtime_raw_linear_precision", "runtime_min_weight"}) {
    ASSERT_TRUE(checks.count(key)) << key;
    EXPECT_TRUE(checks.at(key)["passed"].get<bool>()) << checks.at(key).dump();
  }
  EXPECT_EQ(j["thresholds"]["max_interface_jump"], 1e-6);
}

TEST_F(CliVerifyAdaptive, NegatedCoarseValueFailsAtItsLevel) {
  const std::string good = adaptiveCube();
  DefectSpec planted;
  DefectSpec spec{BakeDefect::ScaleLargestValue, 5, -1.0};
  spec.level = 2;
  const std::string bad = defective(good, "negated_coarse.vdb", spec, &planted);
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string unity = failureOf(r, "partition of unity");
  EXPECT_NE(unity.find(at(planted.sample) + " (level 2 node"), std::string::npos) << r.describe();
  EXPECT_NE(failureOf(r, "min weight"), "") << r.describe();
  EXPECT_NE(failureOf(r, "linear precision"), "") << r.describe();
}

TEST_F(CliVerifyAdaptive, ScaledCoarseValueFails) {
  const std::string good = adaptiveCube();
  DefectSpec planted;
  DefectSpec spec{BakeDefect::ScaleLargestValue, 2, 1.001};
  spec.level = 1;
  const std::string bad = defective(good, "scaled_coarse.vdb", spec, &planted);
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "partition of unity").find(at(planted.sample) + " (level 1 node"), std::string::npos) << r.describe();
}

TEST_F(CliVerifyAdaptive, ScaledFineValueFails) {
  const std::string good = adaptiveCube();
  DefectSpec planted;
  DefectSpec spec{BakeDefect::ScaleLargestValue, 1, 1.001};
  spec.level = 0;
  const std::string bad = defective(good, "scaled_fine.vdb", spec, &planted);
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string unity = failureOf(r, "partition of unity") + failureOf(r, "band partition of unity");
  EXPECT_NE(unity.find(at(planted.sample)), std::string::npos) << r.describe();
}

// A broken interface that keeps every pointwise property: only continuity catches it.
TEST_F(CliVerifyAdaptive, BrokenInterfaceFailsContinuityOnly) {
  const std::string good = adaptiveCube();
  DefectSpec planted;
  const std::string bad = defective(good, "broken_interface.vdb", {BakeDefect::BreakInterface, 0, 1e-4}, &planted);
  const RunResult r = run({"verify", bad, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string line = failureOf(r, "interface continuity");
  EXPECT_NE(line.find(at(planted.sample) + " against level 1"), std::string::npos) << r.describe();
  const auto checks = checksByKey(nlohmann::json::parse(r.out));
  EXPECT_NEAR(checks.at("interface_continuity")["value"].get<double>(), 1e-4, 1e-6);
  for (const char* key : {"partition_of_unity", "linear_precision", "min_weight", "runtime_partition_of_unity",
                          "runtime_linear_precision"})
    EXPECT_TRUE(checks.at(key)["passed"].get<bool>()) << checks.at(key).dump();
}

TEST_F(CliVerifyAdaptive, ModelAndGoldenReadTheLevels) {
  const std::string b = adaptiveCube();
  const RunResult m = run({"verify", b, "--model", insideModel(), "--json"});
  ASSERT_EQ(m.exitCode, 0) << m.describe();
  const nlohmann::json jm = nlohmann::json::parse(m.out);
  EXPECT_EQ(jm["model"]["points_without_data"], 0);
  EXPECT_LE(jm["model"]["max_linear_error_relative"].get<double>(), 1e-5);
  // Against the uniform bake at the same finest voxel: the coarse core's discretisation error
  // (cli_adaptive_bake_test.cpp: 2.5e-3 measured) bounds the difference.
  const std::string uniform = bake("uniform", 40, unitCube(), {"--levels", "1"});
  const RunResult g = run({"verify", b, "--against", uniform, "--max-weight-difference", "5e-3", "--max-rms-weight-difference",
                           "2e-3", "--max-deformation-difference", "5e-3", "--json"});
  ASSERT_EQ(g.exitCode, 0) << g.describe();
  const nlohmann::json jg = nlohmann::json::parse(g.out);
  EXPECT_FALSE(jg["against"]["same_layout"].get<bool>());
  EXPECT_GT(jg["against"]["common_samples"].get<long>(), 40000);
  EXPECT_GT(jg["against"]["max_weight_difference"].get<double>(), 0.0);
}

// Harmonic coordinates of a tetrahedron are its barycentric coordinates: checked whenever the
// cage is one, uniform or adaptive.
TEST_F(CliVerifyAdaptive, TetrahedronIsCheckedAgainstBarycentricCoordinates) {
  for (const std::string levels : {"1", "3"}) {
    // --uniform-coverage 2: a version-2 file even where level 0 covers the small tetrahedron.
    const std::string b = bake("tet" + levels, 40, tetrahedron(), {"--levels", levels, "--uniform-coverage", "2"});
    const RunResult r = run({"verify", b, "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    const auto checks = checksByKey(nlohmann::json::parse(r.out));
    ASSERT_TRUE(checks.count("tetrahedron_barycentric")) << "levels " << levels;
    EXPECT_LE(checks.at("tetrahedron_barycentric")["value"].get<double>(), 1e-5);
  }
  const std::string good = bake("tet1", 40, tetrahedron(), {"--levels", "1"});
  const std::string bad = defective(good, "tet_scaled.vdb", {BakeDefect::ScaleGrid, 1, 1.001});
  EXPECT_NE(failureOf(run({"verify", bad}), "tetrahedron barycentric"), "");
}

// OpenVDB's own tool opens a version-2 bake made by the CLI and lists every level's grids with
// their level metadata (skipped, saying so, when Debian's libopenvdb-tools is missing).
TEST_F(CliVerifyAdaptive, OpensInVdbPrint) {
  const char* tool = "/usr/bin/vdb_print";
  if (!fileExists(tool)) GTEST_SKIP() << tool << " not installed (Debian package libopenvdb-tools): not tested";
  const std::string b = adaptiveCube();
  const auto [status, text] = shellOutput(std::string(tool) + " -l -m '" + b + "'");
  EXPECT_EQ(status, 0) << text;
  for (const char* name : {"w.0_level_0", "w.7_level_0", "w.0_level_1", "w.7_level_2", "leaves_level_0", "leaves_level_2",
                           "cage.sdf", "cagebake.format_version: 2", "cagebake.levels: 3", "MultiResGrid_Level: 2"})
    EXPECT_NE(text.find(name), std::string::npos) << name << " missing in:\n" << text.substr(0, 3000);
}

}  // namespace
}  // namespace cagebake_cli_test
