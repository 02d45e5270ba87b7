// Exit 65 for models, posed cages and weights files; exit 66 (missing input), 69 (memory
// limit), 70 (internal error hook) and 73 (output cannot be written).
#include <sys/stat.h>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliBadData : public CliTest {};

// ---- models ----------------------------------------------------------------------------

TEST_F(CliBadData, NonFiniteModelPoint) {
  const std::string cage = cubeCage();
  const std::string model = input("model.xyz", "0.5 0.5 0.5\n0.2 nan 0.3\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model,
              {"non-finite", "vertex 1"});
}

TEST_F(CliBadData, InfiniteModelPointGreen) {
  const std::string cage = cubeCage();
  const std::string model = input("model.xyz", "0.5 0.5 0.5\n0.2 0.3 inf\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "green"}), 65, model, {"non-finite"});
}

TEST_F(CliBadData, ModelLineThatIsNotAPoint) {
  const std::string cage = cubeCage();
  const std::string model = input("model.xyz", "# a comment\n0.5 0.5 0.5\n0.2 0.3\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model, {"line 3"});
}

TEST_F(CliBadData, EmptyModelPointList) {
  const std::string cage = cubeCage();
  const std::string model = input("model.xyz", "# nothing here\n\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model, {"no points"});
}

TEST_F(CliBadData, EmptyModelMesh) {
  const std::string cage = cubeCage();
  const std::string model = input("model.obj", "");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model, {"empty file"});
}

TEST_F(CliBadData, ModelWithUnsupportedExtension) {
  const std::string cage = cubeCage();
  const std::string model = input("model.foo", xyzText(insideCubePoints()));
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model,
              {"unsupported extension"});
}

TEST_F(CliBadData, ModelWithoutExtensionSaysSo) {
  const std::string cage = cubeCage();
  const std::string model = input("model", xyzText(insideCubePoints()));
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model, {"no file extension"});
}

// Green with --outside error names the first model point outside the cage.
TEST_F(CliBadData, GreenOutsideErrorNamesPoint) {
  const std::string cage = cubeCage();
  std::vector<Point> points = insideCubePoints();
  points.insert(points.begin() + 3, Point{2.0, 0.5, 0.5});  // point 3 is outside
  const std::string model = input("model.xyz", xyzText(points));
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "green", "--outside", "error"}), 65, model,
              {"point 3", "outside"});
}

// ---- posed cages -----------------------------------------------------------------------

TEST_F(CliBadData, PosedCageWithDifferentVertexCount) {
  const std::string w = boundWeights("mvc");
  const std::string posed = input("posed.obj", tetrahedron().obj());
  expectError(run({"deform", w, posed, "-o", path("out.xyz")}), 65, posed, {"4 vertices", "8"});
}

TEST_F(CliBadData, PosedPointListWithDifferentVertexCount) {
  const std::string w = boundWeights("green");
  const std::string posed = input("posed.xyz", tetrahedron().xyz());
  expectError(run({"deform", w, posed, "-o", path("out.xyz")}), 65, posed, {"vertices"});
}

TEST_F(CliBadData, PosedCageWithDifferentTriangles) {
  const std::string w = boundWeights("mvc");
  TestMesh posed = unitCube();
  posed.faces[0] = {0, 3, 1};  // the bottom square split along the other diagonal
  posed.faces[1] = {1, 3, 2};
  expectError(run({"deform", w, input("posed.obj", posed.obj()), "-o", path("out.xyz")}), 65, path("posed.obj"),
              {"topology"});
}

TEST_F(CliBadData, NonFinitePosedCagePointList) {
  const std::string w = boundWeights("mvc");
  std::string text = unitCube().xyz();
  text.replace(0, text.find('\n'), "nan 0 0");
  const std::string posed = input("posed.xyz", text);
  expectError(run({"deform", w, posed, "-o", path("out.xyz")}), 65, posed, {"non-finite"});
}

// Fixed (see CliBadCage.NonFiniteCoordinateInObjCage): a posed cage with "v nan 0 0" used to
// lose that vertex in OpenMesh's OBJ reader, giving a vertex-count mismatch instead.
TEST_F(CliBadData, NonFinitePosedCageObj) {
  const std::string w = boundWeights("mvc");
  const std::string cube = unitCube().obj();
  const std::string posed = input("posed.obj", "v nan 0 0\n" + cube.substr(cube.find('\n') + 1));
  expectError(run({"deform", w, posed, "-o", path("out.xyz")}), 65, posed, {"non-finite"});
}

// ---- weights files ---------------------------------------------------------------------

TEST_F(CliBadData, TruncatedWeightsFile) {
  const std::string w = boundWeights("mvc");
  const std::string good = readFile(w);
  const std::string bad = input("truncated.cbw", good.substr(0, good.size() - 9));
  expectError(run({"deform", bad, path("cube.obj"), "-o", path("out.xyz")}), 65, bad, {"corrupt", "truncated"});
}

TEST_F(CliBadData, WeightsFileTruncatedInsideHeader) {
  const std::string w = boundWeights("green");
  const std::string bad = input("short.cbw", readFile(w).substr(0, 40));
  expectError(run({"deform", bad, path("cube.obj"), "-o", path("out.xyz")}), 65, bad, {"corrupt", "too short"});
}

TEST_F(CliBadData, FlippedByteGivesChecksumMismatch) {
  const std::string w = boundWeights("mvc");
  std::string data = readFile(w);
  data[data.size() / 2] = static_cast<char>(data[data.size() / 2] ^ 0x5a);
  const std::string bad = input("flipped.cbw", data);
  expectError(run({"deform", bad, path("cube.obj"), "-o", path("out.xyz")}), 65, bad, {"checksum mismatch"});
}

TEST_F(CliBadData, FlippedByteIsRefusedByVerifyAndInfo) {
  const std::string w = boundWeights("green");
  std::string data = readFile(w);
  data[data.size() / 2] = static_cast<char>(data[data.size() / 2] ^ 0x01);
  const std::string bad = input("flipped.cbw", data);
  expectError(run({"verify", bad}), 65, bad, {"checksum mismatch"});
  expectError(run({"info", bad}), 65, bad, {"checksum mismatch"});
}

TEST_F(CliBadData, MeshGivenAsWeights) {
  const std::string cage = cubeCage();
  expectError(run({"deform", cage, cage, "-o", path("out.xyz")}), 65, cage, {"not a cagebake weights file"});
}

TEST_F(CliBadData, TextFileGivenAsWeights) {
  const std::string cage = cubeCage();
  const std::string bad = input("notes.cbw", "these are not weights, just a long enough line of text to pass the "
                                             "header size check of the weights reader\n");
  expectError(run({"deform", bad, cage, "-o", path("out.xyz")}), 65, bad, {"not a cagebake weights file"});
  expectError(run({"verify", bad}), 65, bad, {"not a cagebake weights file"});
}

TEST_F(CliBadData, EmptyWeightsFile) {
  const std::string cage = cubeCage();
  const std::string bad = input("empty.cbw", "");
  expectError(run({"deform", bad, cage, "-o", path("out.xyz")}), 65, bad, {"empty file"});
}

TEST_F(CliBadData, CsvWeightsGivenToDeform) {
  const std::string cage = cubeCage(), model = insideModel(), csv = path("w.csv");
  ASSERT_EQ(runCagebake({"bind", cage, model, "-o", csv, "--method", "mvc"}).exitCode, 0);
  expectError(run({"deform", csv, cage, "-o", path("out.xyz")}), 65, csv, {"csv"});
}

TEST_F(CliBadData, CsvWeightsGivenToVerify) {
  const std::string cage = cubeCage(), model = insideModel(), csv = path("w.csv");
  ASSERT_EQ(runCagebake({"bind", cage, model, "-o", csv, "--method", "mvc"}).exitCode, 0);
  expectError(run({"verify", csv}), 65, csv, {"not a cagebake weights file"});
}

// ---- exit 66: missing inputs -----------------------------------------------------------

TEST_F(CliBadData, MissingCage) {
  const std::string model = insideModel(), cage = path("nope.obj");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 66, cage, {"cannot open"});
}

TEST_F(CliBadData, MissingCageWithUnsupportedExtension) {
  const std::string model = insideModel(), cage = path("nope.foo");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 66, cage, {"cannot open"});
}

TEST_F(CliBadData, MissingModel) {
  const std::string cage = cubeCage(), model = path("nope.xyz");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "green"}), 66, model, {"cannot open"});
}

TEST_F(CliBadData, MissingModelMesh) {
  const std::string cage = cubeCage(), model = path("nope.obj");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 66, model, {"cannot open"});
}

TEST_F(CliBadData, MissingWeights) {
  const std::string cage = cubeCage(), w = path("nope.cbw");
  expectError(run({"deform", w, cage, "-o", path("out.xyz")}), 66, w, {"cannot open"});
}

TEST_F(CliBadData, MissingPosedCage) {
  const std::string w = boundWeights("mvc"), posed = path("nope.obj");
  expectError(run({"deform", w, posed, "-o", path("out.xyz")}), 66, posed, {"cannot open"});
}

TEST_F(CliBadData, MissingFileForVerifyAndInfo) {
  const std::string w = path("nope.cbw");
  expectError(run({"verify", w}), 66, w, {"cannot open"});
  expectError(run({"info", w}), 66, w, {"cannot open"});
}

// ---- exit 69: memory limit ---------------------------------------------------------------

TEST_F(CliBadData, MaxMemoryRefusesBind) {
  const std::string cage = cubeCage(), model = input("grid.xyz", xyzText(cubeGridPoints(4)));
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc", "--max-memory", "1K"}), 69, model,
              {"limit"});
}

TEST_F(CliBadData, MaxMemoryRefusesGreenBind) {
  const std::string cage = cubeCage(), model = input("grid.xyz", xyzText(cubeGridPoints(4)));
  expectError(run({"bind", cage, model, "-o", path("w.csv"), "--method", "green", "--max-memory", "1K"}), 69, model,
              {"limit"});
}

TEST_F(CliBadData, GenerousMaxMemoryAllowsBind) {
  const std::string cage = cubeCage(), model = input("grid.xyz", xyzText(cubeGridPoints(4)));
  const RunResult r = run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc", "--max-memory", "64M"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

// ---- exit 70: internal error (testing hook in main.cpp) ----------------------------------

TEST_F(CliBadData, InjectedInternalFault) {
  const std::string cage = cubeCage(), model = insideModel();
  const RunResult r =
      run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}, {"CAGEBAKE_INJECT_FAULT=internal"});
  expectError(r, 70, "", {"internal error"});
}

TEST_F(CliBadData, OtherFaultValuesAreIgnored) {
  const RunResult r = run({"--version"}, {"CAGEBAKE_INJECT_FAULT=nothing"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

// ---- exit 73: output cannot be written ---------------------------------------------------

TEST_F(CliBadData, BindOutputInMissingDirectory) {
  const std::string cage = cubeCage(), model = insideModel(), out = path("no/such/dir/w.cbw");
  expectError(run({"bind", cage, model, "-o", out, "--method", "mvc"}), 73, out, {"does not exist"});
}

TEST_F(CliBadData, BindOutputIsADirectory) {
  const std::string cage = cubeCage(), model = insideModel(), out = path("outdir");
  ASSERT_EQ(mkdir(out.c_str(), 0755), 0);
  expectError(run({"bind", cage, model, "-o", out, "--method", "green"}), 73, out, {"directory"});
}

TEST_F(CliBadData, CsvOutputIsADirectory) {
  const std::string cage = cubeCage(), model = insideModel(), out = path("outdir.csv");
  ASSERT_EQ(mkdir(out.c_str(), 0755), 0);
  expectError(run({"bind", cage, model, "-o", out, "--method", "mvc"}), 73, out, {"directory"});
}

TEST_F(CliBadData, DeformOutputInMissingDirectory) {
  const std::string w = boundWeights("mvc"), out = path("missing/out.obj");
  expectError(run({"deform", w, path("cube.obj"), "-o", out}), 73, out, {"does not exist"});
}

TEST_F(CliBadData, DeformOutputIsADirectory) {
  const std::string w = boundWeights("mvc"), out = path("outdir.xyz");
  ASSERT_EQ(mkdir(out.c_str(), 0755), 0);
  expectError(run({"deform", w, path("cube.obj"), "-o", out}), 73, out, {"directory"});
}

TEST_F(CliBadData, DeformOutputWithUnsupportedExtension) {
  const std::string w = boundWeights("mvc"), out = path("out.foo");
  expectError(run({"deform", w, path("cube.obj"), "-o", out}), 73, out, {"unsupported"});
}

TEST_F(CliBadData, OutputThatIsAnInputIsRefused) {
  const std::string cage = cubeCage();
  const std::string model = input("model.xyz", "0.5 0.5 0.5\n0.2 0.3 0.4\n");
  const std::string before = readFile(model);
  expectError(run({"bind", cage, model, "-o", model, "--method", "mvc"}), 73, model, {"overwrite the input"});
  EXPECT_EQ(readFile(model), before);
  const std::string cageBefore = readFile(cage);
  expectError(run({"bind", cage, model, "-o", cage, "--method", "green"}), 73, cage, {"overwrite the input"});
  EXPECT_EQ(readFile(cage), cageBefore);
}

}  // namespace
}  // namespace cagebake_cli_test
