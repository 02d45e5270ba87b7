// Exit 0: bind, deform, info, verify, --version, --help, --json, and warnings that do not fail.
#include <nlohmann/json.hpp>

#include <algorithm>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliSuccess : public CliTest {};

TEST_F(CliSuccess, BindMvcWritesWeights) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "mvc"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_TRUE(fileExists(w));
  EXPECT_EQ(r.err, "") << r.describe();
  EXPECT_NE(r.out.find("bound 5 points to 8 cage vertices with mvc"), std::string::npos) << r.describe();
  // Exactly one new entry: the output (no temporary left beside it).
  EXPECT_EQ(dir_.entries(), (std::set<std::string>{"cube.obj", "model.xyz", "w.cbw"}));
}

TEST_F(CliSuccess, BindGreenWritesWeights) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "green"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_TRUE(fileExists(w));
  EXPECT_EQ(r.err, "") << r.describe();
  EXPECT_NE(r.out.find("with green"), std::string::npos) << r.describe();
  EXPECT_EQ(dir_.entries(), (std::set<std::string>{"cube.obj", "model.xyz", "w.cbw"}));
}

TEST_F(CliSuccess, BindGreenOutsideErrorPassesWhenAllPointsInside) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "green", "--outside", "error"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_TRUE(fileExists(w));
}

TEST_F(CliSuccess, BindJsonPrintsValidSummary) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "mvc", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.front(), '{') << r.describe();
  EXPECT_NE(r.out.find("\"points\""), std::string::npos) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << "stdout is not one JSON document\n" << r.describe();
  EXPECT_EQ(j.at("command"), "bind");
  EXPECT_EQ(j.at("method"), "mvc");
  EXPECT_EQ(j.at("points"), 5);
  EXPECT_EQ(j.at("cage_vertices"), 8);
  EXPECT_EQ(j.at("cage_triangles"), 12);
  EXPECT_LT(j.at("max_unity_error").get<double>(), 1e-12);
  EXPECT_LT(j.at("max_linear_error_relative").get<double>(), 1e-12);
}

TEST_F(CliSuccess, BindGreenJsonPrintsValidSummary) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "green", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.describe();
  EXPECT_EQ(j.at("method"), "green");
  EXPECT_EQ(j.at("points"), 5);
  EXPECT_EQ(j.at("outside_policy"), "extend");
  EXPECT_EQ(j.at("points_extended"), 0);
}

TEST_F(CliSuccess, BindCsvWritesDenseText) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.csv");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "green"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const std::vector<std::string> lines = splitLines(readFile(w));
  ASSERT_EQ(lines.size(), 6u);  // header + one row per model point
  EXPECT_TRUE(startsWith(lines[0], "w0,w1,w2,w3,w4,w5,w6,w7,psi0,")) << lines[0];
  EXPECT_EQ(std::count(lines[1].begin(), lines[1].end(), ','), 8 + 12 - 1) << lines[1];
}

// At the rest pose the deformed model is the rest model: x' = x + sum w (c' - c) with c' = c.
TEST_F(CliSuccess, DeformMvcAtRestPoseReproducesModel) {
  const std::string w = boundWeights("mvc"), out = path("out.xyz");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), insideCubePoints()), 1e-9);
  EXPECT_NE(r.out.find("deformed 5 points (mvc)"), std::string::npos) << r.describe();
}

TEST_F(CliSuccess, DeformGreenAtRestPoseReproducesModel) {
  const std::string w = boundWeights("green"), out = path("out.xyz");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), insideCubePoints()), 1e-9);
}

// Writing an .obj works and keeps the points.
TEST_F(CliSuccess, DeformToObjWritesPoints) {
  const std::string w = boundWeights("mvc"), out = path("out.obj");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  ASSERT_TRUE(fileExists(out));
  EXPECT_LE(maxDifference(parseObjVertices(readFile(out)), insideCubePoints()), 1e-6);
  EXPECT_EQ(dir_.entries(), (std::set<std::string>{"cube.obj", "model.xyz", "mvc.cbw", "out.obj"}));
}

// Fixed: OBJ output used to be written in single precision by OpenMesh 9's OBJ writer
// ("0.3" came out as 0.30000001192092896); cagebake's own writer uses 17 digits.
TEST_F(CliSuccess, DeformToObjKeepsDoublePrecision) {
  const std::string w = boundWeights("mvc"), out = path("out.obj");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseObjVertices(readFile(out)), insideCubePoints()), 1e-9);
}

// Fixed: OBJ input used to be read in single precision (OpenMesh 9's OBJ reader parses into
// Vec3f), so a model given as .obj was bound at float-rounded positions.
TEST_F(CliSuccess, ObjModelKeepsDoublePrecision) {
  TestMesh model;
  model.vertices = insideCubePoints();
  model.faces = {{0, 1, 2}, {0, 2, 3}, {1, 3, 4}};
  const std::string cage = cubeCage(), m = input("model.obj", model.obj()), w = path("w.cbw"),
                    out = path("out.xyz");
  ASSERT_EQ(run({"bind", cage, m, "-o", w, "--method", "mvc"}).exitCode, 0);
  const RunResult r = run({"deform", w, cage, "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), insideCubePoints()), 1e-9);
}

TEST_F(CliSuccess, DeformObjModelKeepsFaces) {
  TestMesh model;
  model.vertices = insideCubePoints();
  model.faces = {{0, 1, 2}, {0, 2, 3}, {1, 3, 4}};
  const std::string cage = cubeCage(), m = input("model.obj", model.obj()), w = path("w.cbw"),
                    out = path("out.obj");
  ASSERT_EQ(run({"bind", cage, m, "-o", w, "--method", "mvc"}).exitCode, 0);
  const RunResult r = run({"deform", w, cage, "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const std::vector<std::string> lines = splitLines(readFile(out));
  EXPECT_EQ(std::count_if(lines.begin(), lines.end(), [](const std::string& l) { return startsWith(l, "f "); }), 3);
}

// Mean value coordinates have linear precision: a translated and scaled cage moves the
// model by the same affine map.
TEST_F(CliSuccess, DeformMvcFollowsAffinePose) {
  const std::string w = boundWeights("mvc"), out = path("out.xyz");
  TestMesh posed = unitCube();
  for (Point& p : posed.vertices) p = {2.0 * p[0] + 0.25, 2.0 * p[1] - 0.5, 2.0 * p[2] + 1.0};
  const std::string posedPath = input("posed.obj", posed.obj());
  const RunResult r = run({"deform", w, posedPath, "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  std::vector<Point> expected = insideCubePoints();
  for (Point& p : expected) p = {2.0 * p[0] + 0.25, 2.0 * p[1] - 0.5, 2.0 * p[2] + 1.0};
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), expected), 1e-9);
}

// A point list with the rest cage's vertex count is a valid posed cage (positions only).
TEST_F(CliSuccess, DeformAcceptsPosedCageAsPointList) {
  const std::string w = boundWeights("mvc"), out = path("out.xyz");
  const std::string posed = input("posed.xyz", unitCube().xyz());
  const RunResult r = run({"deform", w, posed, "-o", out});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_LE(maxDifference(parseXyz(readFile(out)), insideCubePoints()), 1e-9);
}

TEST_F(CliSuccess, DeformJsonPrintsValidSummary) {
  const std::string w = boundWeights("green"), out = path("out.xyz");
  const RunResult r = run({"deform", w, path("cube.obj"), "-o", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.describe();
  EXPECT_EQ(j.at("command"), "deform");
  EXPECT_EQ(j.at("method"), "green");
  EXPECT_EQ(j.at("points"), 5);
}

TEST_F(CliSuccess, InfoDescribesCage) {
  const std::string cage = cubeCage();
  const RunResult r = run({"info", cage});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("kind: mesh"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("vertices: 8"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("faces: 12"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("valid_cage: true"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("triangulation:"), std::string::npos) << r.describe();
}

TEST_F(CliSuccess, InfoDescribesModelPointList) {
  const std::string model = insideModel();
  const RunResult r = run({"info", model});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("kind: points"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("vertices: 5"), std::string::npos) << r.describe();
}

TEST_F(CliSuccess, InfoDescribesWeights) {
  const std::string w = boundWeights("green");
  const RunResult r = run({"info", w, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.describe();
  EXPECT_EQ(j.at("kind"), "weights");
  EXPECT_EQ(j.at("method"), "green");
  EXPECT_EQ(j.at("points"), 5);
  EXPECT_EQ(j.at("cage_vertices"), 8);
  EXPECT_EQ(j.at("cage_triangles"), 12);
}

TEST_F(CliSuccess, InfoReportsInvalidCageWithoutFailing) {
  TestMesh open = unitCube();
  open.faces.pop_back();
  const std::string cage = input("open.obj", open.obj());
  const RunResult r = run({"info", cage});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("valid_cage: false"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("open boundary"), std::string::npos) << r.describe();
}

TEST_F(CliSuccess, VerifyPassesForMvcWeights) {
  const std::string w = boundWeights("mvc");
  const RunResult r = run({"verify", w});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("all checks passed"), std::string::npos) << r.describe();
}

TEST_F(CliSuccess, VerifyPassesForGreenWeights) {
  const std::string w = boundWeights("green");
  const RunResult r = run({"verify", w, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.describe();
  EXPECT_EQ(j.at("passed"), true);
  EXPECT_TRUE(j.at("failures").empty());
}

TEST_F(CliSuccess, VersionPrintsVersion) {
  const RunResult r = run({"--version"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(splitLines(r.out), std::vector<std::string>{"cagebake 0.1.0"}) << r.describe();
}

TEST_F(CliSuccess, HelpListsSubcommands) {
  const RunResult r = run({"--help"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  for (const char* word : {"Usage", "bind", "deform", "info", "verify"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.describe();
}

TEST_F(CliSuccess, SubcommandHelp) {
  const RunResult r = run({"bind", "--help"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  for (const char* word : {"--method", "--outside", "--max-memory", "--threads", "--json", "--quiet"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.describe();
}

TEST_F(CliSuccess, QuietPrintsNothing) {
  const std::string cage = cubeCage(), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "mvc", "--quiet", "--threads", "1"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
}

// An unreferenced cage vertex is allowed: a warning, zero weight, exit 0.
TEST_F(CliSuccess, UnreferencedCageVertexWarnsButBinds) {
  TestMesh cube = unitCube();
  cube.vertices.push_back({5, 5, 5});
  const std::string cage = input("cage.obj", cube.obj()), model = insideModel(), w = path("w.cbw");
  const RunResult r = run({"bind", cage, model, "-o", w, "--method", "mvc"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_TRUE(fileExists(w));
  EXPECT_TRUE(containsNoCase(r.err, "warning")) << r.describe();
  EXPECT_TRUE(containsNoCase(r.err, "unreferenced")) << r.describe();
  EXPECT_NE(r.err.find(cage), std::string::npos) << r.describe();
  // The bound weights still deform correctly and verify.
  const RunResult v = run({"verify", w});
  EXPECT_EQ(v.exitCode, 0) << v.describe();
}

}  // namespace
}  // namespace cagebake_cli_test
