// `cagebake verify BAKE.vdb` (docs/verify.md): a good bake passes every check; planted defects
// (a scaled or changed weight grid, a moved cage, a missed tolerance) are flagged one line per
// failed check with exit 1, or refused (exit 65) when the file contradicts itself; --model,
// --against and --json REPORT.
#include <nlohmann/json.hpp>

#include <cmath>

#include "cli_verify_bake_fixture.h"

namespace cagebake_cli_test {
namespace {

nlohmann::json parseJson(const std::string& text) { return nlohmann::json::parse(text); }

TEST_F(CliVerifyBake, GoodBakePassesEveryCheck) {
  const std::string b = bake("cube", 20);
  const RunResult r = run({"verify", b});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.out, "verify: all checks passed for " + b + "\n");
  EXPECT_EQ(r.err, "");
  expectNoNewFiles();
}

TEST_F(CliVerifyBake, JsonListsEveryCheckWithItsDefaultThreshold) {
  const std::string b = bake("cube", 20);
  const RunResult r = run({"verify", b, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto j = parseJson(r.out);
  EXPECT_EQ(j["command"], "verify");
  EXPECT_EQ(j["kind"], "bake");
  EXPECT_EQ(j["passed"], true);
  EXPECT_TRUE(j["failures"].empty());
  EXPECT_EQ(j["cage_vertices"], 8);
  EXPECT_GT(j["interior_samples"].get<long>(), 19 * 19 * 19);
  EXPECT_LE(j["max_unity_error"].get<double>(), 1e-6);
  EXPECT_LE(j["max_linear_error_relative"].get<double>(), 1e-5);
  EXPECT_GE(j["min_weight"].get<double>(), -1e-7);
  const auto& t = j["thresholds"];
  EXPECT_EQ(t["max_unity_error"], 1e-6);
  EXPECT_EQ(t["min_weight"], -1e-7);
  EXPECT_EQ(t["max_weight"], 1 + 1e-7);
  EXPECT_EQ(t["max_linear_error"], 1e-5);
  EXPECT_EQ(t["max_residual"], j["residual_target"]);
  EXPECT_EQ(t["max_outside_fraction"], 0.0);
  std::vector<std::string> keys;
  for (const auto& c : j["checks"]) {
    keys.push_back(c["key"]);
    EXPECT_TRUE(c["passed"].get<bool>()) << c.dump();
  }
  EXPECT_EQ(keys, (std::vector<std::string>{"finite_weights", "partition_of_unity", "min_weight", "max_weight",
                                            "linear_precision", "band_partition_of_unity", "band_linear_precision",
                                            "residual", "convergence", "table_section"}));
  EXPECT_EQ(t["max_band_unity_error"], 1e-5);
  EXPECT_EQ(t["max_band_linear_error"], 1e-4);
  EXPECT_GT(j["band_samples"].get<long>(), 0);
  EXPECT_LE(j["band_max_unity_error"].get<double>(), 1e-6);  // sound band: float storage only
  EXPECT_LE(j["band_max_linear_error_relative"].get<double>(), 1e-6);
  EXPECT_TRUE(j["model"].is_null());
  EXPECT_TRUE(j["against"].is_null());
}

TEST_F(CliVerifyBake, JsonReportGoesToAFileAndTheSummaryStaysOnStdout) {
  const std::string b = bake("cube", 16), report = path("report.json");
  const RunResult r = run({"verify", b, "--json", report});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.out, "verify: all checks passed for " + b + "\n");
  const auto j = parseJson(readFile(report));
  EXPECT_EQ(j["kind"], "bake");
  EXPECT_EQ(j["passed"], true);
  // The flag alone (or "-") keeps the common meaning: the document on stdout, also when it
  // comes before FILE.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"verify", b, "--json"}, {"verify", "--json", b}, {"verify", b, "--json", "-"}}) {
    const RunResult s = run(args);
    ASSERT_EQ(s.exitCode, 0) << s.describe();
    EXPECT_EQ(parseJson(s.out)["file"], b);
    expectNoNewFiles();
  }
  // --quiet silences the summary, not the file.
  const RunResult q = run({"verify", b, "--quiet", "--json=" + path("q.json")});
  EXPECT_EQ(q.exitCode, 0) << q.describe();
  EXPECT_EQ(q.out, "");
  EXPECT_TRUE(fileExists(path("q.json")));
}

TEST_F(CliVerifyBake, JsonReportIsWrittenForWeightsFilesToo) {
  const std::string w = boundWeights("mvc"), report = path("w.json");
  const RunResult r = run({"verify", w, "--json", report});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto j = parseJson(readFile(report));
  EXPECT_EQ(j["method"], "mvc");
  EXPECT_EQ(j["passed"], true);
}

TEST_F(CliVerifyBake, JsonReportThatCannotBeWrittenIsExit73BeforeAnyWork) {
  const std::string b = bake("cube", 16);
  expectError(run({"verify", b, "--json", path("missing/report.json")}), 73, "report.json", {"does not exist"});
  expectError(run({"verify", b, "--json", b}), 73, b, {});
}

TEST_F(CliVerifyBake, ScaledWeightGridFailsPartitionOfUnityAndLinearPrecision) {
  const std::string good = bake("cube", 20);
  const std::string bad = defective(good, "scaled.vdb", {BakeDefect::ScaleGrid, 3, 1.05});
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const auto failures = checkFailures(r);
  EXPECT_EQ(splitLines(r.err).size(), failures.size()) << "only check lines expected on stderr\n" << r.describe();
  for (const std::string& f : failures) EXPECT_TRUE(startsWith(f, "cagebake: check failed: " + bad + ": ")) << f;
  const std::string unity = failureOf(r, "partition of unity");
  EXPECT_NE(unity.find("max |sum w - 1| = "), std::string::npos) << r.describe();
  EXPECT_NE(unity.find("exceeds 1.000e-06"), std::string::npos) << r.describe();
  EXPECT_NE(failureOf(r, "linear precision"), "") << r.describe();
  EXPECT_EQ(failureOf(r, "residual"), "") << r.describe();
  EXPECT_NE(r.out.find(std::to_string(failures.size()) + " checks failed for " + bad), std::string::npos) << r.describe();
  expectNoNewFiles();
}

// The exterior band (values beside the cage, which trilinear sampling reads for points within
// a voxel of it): a negated or scaled band value is a failed check, located at its sample; the
// interior checks still pass.
TEST_F(CliVerifyBake, NegatedBandValueFailsTheBandChecks) {
  const std::string good = bake("cube", 20);
  DefectSpec planted;
  const std::string bad = defective(good, "negated_band.vdb", {BakeDefect::ScaleBandValue, 3, -1.0}, &planted);
  const RunResult r = run({"verify", bad, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string at = "at sample (" + std::to_string(planted.sample[0]) + ", " + std::to_string(planted.sample[1]) + ", " +
                         std::to_string(planted.sample[2]) + ")";
  for (const char* check : {"band partition of unity", "band linear precision"})
    EXPECT_NE(failureOf(r, check).find(at), std::string::npos) << check << "\n" << r.describe();
  for (const char* check : {"partition of unity", "linear precision", "min weight", "max weight"})
    EXPECT_EQ(failureOf(r, check), "") << check << "\n" << r.describe();
  EXPECT_EQ(checkFailures(r).size(), 2u) << r.describe();
  const auto j = parseJson(r.out);
  EXPECT_EQ(j["worst_band_unity_sample"], (std::vector<int>{planted.sample[0], planted.sample[1], planted.sample[2]}));
}

TEST_F(CliVerifyBake, ScaledBandValueFailsBandPartitionOfUnity) {
  const std::string good = bake("cube", 20);
  for (double factor : {1.001, 0.999, 2.0}) {
    const std::string bad = defective(good, "scaled_band.vdb", {BakeDefect::ScaleBandValue, 5, factor});
    const RunResult r = run({"verify", bad});
    EXPECT_EQ(r.exitCode, 1) << factor << "\n" << r.describe();
    EXPECT_NE(failureOf(r, "band partition of unity").find("exceeds 1.000e-05"), std::string::npos) << factor << "\n" << r.describe();
    EXPECT_EQ(failureOf(r, "partition of unity"), "") << r.describe();
  }
  // The same bake unchanged passes, and the band thresholds are options.
  EXPECT_EQ(run({"verify", good, "--quiet"}).exitCode, 0);
  const std::string bad = defective(good, "scaled_band.vdb", {BakeDefect::ScaleBandValue, 5, 2.0});
  const RunResult loose = run({"verify", bad, "--max-band-unity-error", "10", "--max-band-linear-error", "10", "--quiet"});
  EXPECT_EQ(loose.exitCode, 0) << loose.describe();
}

TEST_F(CliVerifyBake, ChangedWeightValueIsFlaggedAtItsSample) {
  const std::string good = bake("cube", 20);
  DefectSpec spec{BakeDefect::SetValue, 0};
  spec.value = 1.5;
  spec.sample = {14, 14, 14};  // inside: the cube spans samples 4 .. 24
  const std::string bad = defective(good, "changed.vdb", spec);
  const RunResult r = run({"verify", bad, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  for (const char* check : {"partition of unity", "max weight", "linear precision"})
    EXPECT_NE(failureOf(r, check).find("at sample (14, 14, 14)"), std::string::npos) << check << "\n" << r.describe();
  EXPECT_NE(failureOf(r, "max weight").find("(vertex 0)"), std::string::npos) << r.describe();
  const auto j = parseJson(r.out);
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["failures"].size(), checkFailures(r).size());
  EXPECT_EQ(j["worst_unity_sample"], (std::vector<int>{14, 14, 14}));
}

TEST_F(CliVerifyBake, NegativeWeightFailsMinWeight) {
  const std::string good = bake("cube", 20);
  DefectSpec spec{BakeDefect::SetValue, 6};
  spec.value = -0.02;
  spec.sample = {10, 12, 14};
  const RunResult r = run({"verify", defective(good, "negative.vdb", spec)});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::string line = failureOf(r, "min weight");
  EXPECT_NE(line.find("min w_i = -2.000e-02 at sample (10, 12, 14) (vertex 6) is below -1.000e-07"), std::string::npos)
      << r.describe();
}

TEST_F(CliVerifyBake, CageThatContradictsItsFingerprintIsRefused) {
  const std::string good = bake("cube", 16);
  const std::string bad = defective(good, "stale.vdb", {BakeDefect::StaleFingerprint, 6});
  expectError(run({"verify", bad}), 65, bad, {"does not match its fingerprint"});
}

TEST_F(CliVerifyBake, WrongCageFailsLinearPrecisionAndIsRefusedAsAGolden) {
  const std::string good = bake("cube", 20);
  const std::string moved = defective(good, "moved.vdb", {BakeDefect::MoveCageVertex, 6});
  const RunResult r = run({"verify", moved});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "linear precision"), "") << r.describe();
  EXPECT_EQ(failureOf(r, "partition of unity"), "") << r.describe();
  // Against a bake of another cage: refused before comparing anything.
  expectError(run({"verify", good, "--against", moved}), 65, moved, {"another cage", "fingerprint"});
  expectError(run({"verify", moved, "--against", good}), 65, good, {"another cage"});
}

TEST_F(CliVerifyBake, MissedToleranceFailsResidualAndConvergence) {
  const std::string good = bake("cube", 16);
  const std::string bad = defective(good, "inexact.vdb", {BakeDefect::MissedTolerance, 2, 31.0});
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "residual").find("max residual = 3.100e-08 exceeds 1.000e-09"), std::string::npos) << r.describe();
  EXPECT_NE(failureOf(r, "convergence").find("(vertex 2: 3.100e-08)"), std::string::npos) << r.describe();
  EXPECT_EQ(checkFailures(r).size(), 2u) << r.describe();
  // A real one: capped iterations, written with --allow-inexact.
  const std::string real = bake("capped", 16, unitCube(), {"--max-iterations", "1", "--allow-inexact"});
  const RunResult c = run({"verify", real, "--json"});
  EXPECT_EQ(c.exitCode, 1) << c.describe();
  EXPECT_NE(failureOf(c, "residual"), "") << c.describe();
  EXPECT_NE(failureOf(c, "convergence"), "") << c.describe();
  EXPECT_FALSE(parseJson(c.out)["unconverged_vertices"].empty());
}

TEST_F(CliVerifyBake, ThresholdOptionsOverrideTheDefaults) {
  const std::string good = bake("cube", 16);
  const std::string scaled = defective(good, "scaled.vdb", {BakeDefect::ScaleGrid, 3, 1.05});
  EXPECT_EQ(run({"verify", scaled, "--max-unity-error", "0.1", "--max-linear-error", "0.1"}).exitCode, 1);  // the band too
  EXPECT_EQ(run({"verify", scaled, "--max-unity-error", "0.1", "--max-linear-error", "0.1", "--max-band-unity-error", "0.1",
                 "--max-band-linear-error", "0.1"})
                .exitCode,
            0);
  const std::string inexact = defective(good, "inexact.vdb", {BakeDefect::MissedTolerance, 2, 31.0});
  EXPECT_EQ(run({"verify", inexact, "--max-residual", "1e-6"}).exitCode, 0);
  // Tighter than the bake can do: fails.
  const RunResult r = run({"verify", good, "--max-unity-error", "1e-12", "--min-weight", "0.01", "--max-weight", "0.5"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  for (const char* check : {"partition of unity", "min weight", "max weight"}) EXPECT_NE(failureOf(r, check), "") << check;
}

TEST_F(CliVerifyBake, ModelPointsInsideTheCagePass) {
  const std::string b = bake("cube", 20);
  const RunResult r = run({"verify", b, "--model", insideModel(), "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto m = parseJson(r.out)["model"];
  EXPECT_EQ(m["points"], 5);
  EXPECT_EQ(m["points_outside"], 0);
  EXPECT_EQ(m["outside_fraction"], 0.0);
  EXPECT_LE(m["max_linear_error_relative"].get<double>(), 1e-5);
  EXPECT_LE(m["max_raw_unity_error"].get<double>(), 1e-6);
}

TEST_F(CliVerifyBake, ModelPointsOutsideTheCageCountAsCoverage) {
  const std::string b = bake("cube", 20);
  std::vector<Point> points = insideCubePoints();
  points.push_back({1.5, 0.5, 0.5});
  const std::string model = input("poking.xyz", xyzText(points));
  const RunResult r = run({"verify", b, "--model", model});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "model coverage").find("(1 of 6 points; first: point 5)"), std::string::npos) << r.describe();
  EXPECT_EQ(failureOf(r, "model linear precision"), "") << r.describe();
  EXPECT_EQ(run({"verify", b, "--model", model, "--max-outside-fraction", "0.2"}).exitCode, 0);
}

TEST_F(CliVerifyBake, AgainstTheSameBakeEverythingIsEqual) {
  const std::string a = bake("a", 20), b = bake("b", 20);
  const RunResult r = run({"verify", a, "--against", b, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto g = parseJson(r.out)["against"];
  EXPECT_EQ(g["same_layout"], true);
  EXPECT_EQ(g["max_weight_difference"], 0.0);
  EXPECT_EQ(g["rms_weight_difference"], 0.0);
  EXPECT_EQ(g["max_deformation_difference_relative"], 0.0);
  EXPECT_EQ(g["poses"], 3);
  EXPECT_EQ(g["common_samples"], parseJson(r.out)["interior_samples"]);
}

TEST_F(CliVerifyBake, AgainstAFinerBakeComparesTrilinearly) {
  const std::string coarse = bake("coarse", 16), fine = bake("fine", 32);
  // The defaults are regression bars: the discretisation difference between resolutions fails them.
  const RunResult r = run({"verify", coarse, "--against", fine, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "golden weight difference"), "") << r.describe();
  const auto j = parseJson(r.out);
  const auto g = j["against"];
  EXPECT_EQ(g["same_layout"], false);
  EXPECT_EQ(g["common_samples"], j["interior_samples"]);
  EXPECT_GT(g["max_weight_difference"].get<double>(), 1e-4);
  EXPECT_LT(g["max_weight_difference"].get<double>(), 1e-2);  // measured 2.3e-3
  EXPECT_LT(g["rms_weight_difference"].get<double>(), 1e-3);  // 2.8e-4
  EXPECT_LT(g["max_deformation_difference_relative"].get<double>(), 5e-3);  // 1.0e-3
  const RunResult loose = run({"verify", coarse, "--against", fine, "--max-weight-difference", "1e-2",
                               "--max-rms-weight-difference", "1e-3", "--max-deformation-difference", "5e-3"});
  EXPECT_EQ(loose.exitCode, 0) << loose.describe();
}

TEST_F(CliVerifyBake, AgainstAPerturbedGoldenIsFlagged) {
  const std::string good = bake("cube", 16);
  const std::string golden = defective(good, "golden.vdb", {BakeDefect::ScaleGrid, 5, 1.05});
  const RunResult r = run({"verify", good, "--against", golden});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(failureOf(r, "golden weight difference").find("(vertex 5)"), std::string::npos) << r.describe();
  EXPECT_NE(failureOf(r, "golden rms weight difference"), "") << r.describe();
  EXPECT_NE(failureOf(r, "golden deformation difference"), "") << r.describe();
  EXPECT_EQ(failureOf(r, "partition of unity"), "") << "this bake itself is fine\n" << r.describe();
}

TEST_F(CliVerifyBake, UsageAndInputErrors) {
  const std::string b = bake("cube", 16), w = boundWeights("mvc");
  expectError(run({"verify", w, "--model", insideModel()}), 64, "--model", {"bakes (.vdb) only", "weights file"});
  expectError(run({"verify", w, "--against", b}), 64, "--against", {"bakes (.vdb) only"});
  expectError(run({"verify", w, "--report", path("r")}), 64, "--report", {"bakes (.vdb) only"});
  expectError(run({"verify", b, "--max-outside-fraction", "2"}), 64, "", {"--max-outside-fraction"});
  expectError(run({"verify", b, "--max-outside-fraction", "0.5"}), 64, "--max-outside-fraction", {"needs --model"});
  expectError(run({"verify", b, "--max-weight-difference", "0.5"}), 64, "--max-weight-difference", {"needs --against"});
  expectError(run({"verify", b, "--report-vertices", "0,1"}), 64, "--report-vertices", {"needs --report"});
  expectError(run({"verify", b, "--report", path("r"), "--report-vertices", "0,x"}), 64, "--report-vertices", {"not a list"});
  expectError(run({"verify", b, "--report", path("r"), "--report-vertices", "8"}), 64, "--report-vertices",
              {"vertex 8 does not exist", "8 vertices"});
  expectError(run({"verify", "--json"}), 64, "", {"file", "required"});
  expectError(run({"verify", path("none.vdb")}), 66, "none.vdb", {});
  expectError(run({"verify", input("text.vdb", "not a bake\n")}), 65, "text.vdb", {});
  expectError(run({"verify", b, "--model", path("none.xyz")}), 66, "none.xyz", {});
  expectError(run({"verify", b, "--against", path("none.vdb")}), 66, "none.vdb", {});
}

}  // namespace
}  // namespace cagebake_cli_test
