// Mesh input and output through the CLI: double precision in .obj/.off/.ply/.om, the strict
// .obj/.off/.xyz readers (nothing dropped, implausible headers refused before allocating,
// binary garbage refused), and the .stl and .om writers.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

// A model strictly inside the unit cube whose coordinates are not binary fractions (any
// float rounding shows at 1e-8), with a triangle, a quad and a pentagon.
TestMesh decimalModel() {
  TestMesh m;
  m.vertices = {{0.1, 0.3, 0.7}, {0.3, 0.7, 0.1}, {0.7, 0.1, 0.3}, {0.7, 0.3, 0.1},
                {0.3, 0.1, 0.7}, {0.1, 0.7, 0.3}, {0.123456789012345, 0.3333333333333333, 0.9}};
  m.faces = {{0, 1, 2}, {2, 3, 4, 5}, {5, 6, 0, 1, 3}};
  return m;
}

// True when every coordinate agrees to `relative` (relative to the larger magnitude).
::testing::AssertionResult sameTo(const std::vector<Point>& got, const std::vector<Point>& want, double relative) {
  if (got.size() != want.size())
    return ::testing::AssertionFailure() << got.size() << " points, expected " << want.size();
  for (std::size_t i = 0; i < got.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double scale = std::max(std::abs(got[i][k]), std::abs(want[i][k]));
      if (!(std::abs(got[i][k] - want[i][k]) <= relative * scale)) {
        std::ostringstream s;
        s.precision(17);
        s << "point " << i << " coordinate " << k << ": " << got[i][k] << " != " << want[i][k];
        return ::testing::AssertionFailure() << s.str();
      }
    }
  return ::testing::AssertionSuccess();
}

// The lines of `text` that are neither blank nor '#' comments.
std::vector<std::string> contentLines(const std::string& text) {
  std::vector<std::string> out;
  for (std::string line : splitLines(text)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") != std::string::npos) out.push_back(line);
  }
  return out;
}

std::vector<int> ints(const std::string& line) {
  std::istringstream s(line);
  std::vector<int> v;
  int i;
  while (s >> i) v.push_back(i);
  return v;
}

Point point(const std::string& line) {
  std::istringstream s(line);
  Point p{NAN, NAN, NAN};
  s >> p[0] >> p[1] >> p[2];
  return p;
}

struct ParsedMesh {
  std::vector<Point> vertices;
  std::vector<std::vector<int>> faces;  // 0-based
};

ParsedMesh parseObj(const std::string& text) {
  ParsedMesh m;
  m.vertices = parseObjVertices(text);
  for (const std::string& line : contentLines(text))
    if (startsWith(line, "f ")) {
      std::vector<int> f = ints(line.substr(2));
      for (int& i : f) --i;
      m.faces.push_back(f);
    }
  return m;
}

ParsedMesh parseOff(const std::string& text) {
  ParsedMesh m;
  const std::vector<std::string> lines = contentLines(text);
  if (lines.size() < 2 || lines[0] != "OFF") return m;
  const std::vector<int> counts = ints(lines[1]);
  if (counts.size() != 3 || lines.size() != 2u + counts[0] + counts[1]) return m;
  for (int i = 0; i < counts[0]; ++i) m.vertices.push_back(point(lines[2 + i]));
  for (int i = 0; i < counts[1]; ++i) {
    std::vector<int> f = ints(lines[2 + counts[0] + i]);
    if (f.empty() || f[0] + 1 != static_cast<int>(f.size())) return {};
    m.faces.emplace_back(f.begin() + 1, f.end());
  }
  return m;
}

ParsedMesh parsePly(const std::string& text) {
  ParsedMesh m;
  const std::vector<std::string> lines = splitLines(text);
  std::size_t i = 0, nv = 0, nf = 0;
  for (; i < lines.size() && lines[i] != "end_header"; ++i) {
    if (startsWith(lines[i], "element vertex ")) nv = std::stoul(lines[i].substr(15));
    if (startsWith(lines[i], "element face ")) nf = std::stoul(lines[i].substr(13));
  }
  if (i == lines.size() || lines.size() != i + 1 + nv + nf) return m;
  for (std::size_t k = 0; k < nv; ++k) m.vertices.push_back(point(lines[i + 1 + k]));
  for (std::size_t k = 0; k < nf; ++k) {
    std::vector<int> f = ints(lines[i + 1 + nv + k]);
    if (f.empty() || f[0] + 1 != static_cast<int>(f.size())) return {};
    m.faces.emplace_back(f.begin() + 1, f.end());
  }
  return m;
}

// Deterministic bytes (a linear congruential generator), every value 0..255 included.
std::string garbage(std::size_t size, std::uint32_t seed) {
  std::string out;
  while (out.size() < size) {
    seed = seed * 1664525u + 1013904223u;
    out.push_back(static_cast<char>(seed >> 24));
  }
  return out;
}

class CliMeshIo : public CliTest {
 protected:
  // Binds `model` (written as <name>) to the unit cube with MVC; returns the weights path.
  std::string bindModel(const std::string& name, const std::string& contents) {
    const std::string cage = cubeCage(), model = input(name, contents), w = path("w.cbw");
    const RunResult r = runCagebake({"bind", cage, model, "-o", w, "--method", "mvc"});
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    return w;
  }
  // Deforms `w` by the rest cube to out.<ext>; asserts success and that nothing else appeared.
  std::string deformAtRest(const std::string& w, const std::string& ext) {
    const std::string out = path("out." + ext);
    const RunResult r = run({"deform", w, path("cube.obj"), "-o", out});
    EXPECT_FALSE(r.signaled) << r.describe();
    EXPECT_EQ(r.exitCode, 0) << r.describe();
    std::set<std::string> expected = before_;
    expected.insert("out." + ext);
    EXPECT_EQ(dir_.entries(), expected) << "temporary file left behind";
    return out;
  }
};

// ---- double precision ------------------------------------------------------------------

// Mean value coordinates reproduce the rest model exactly at the rest pose (x + sum w * 0),
// so every mesh output must give back the .obj model's decimal coordinates to the last bit,
// and its faces verbatim.
TEST_F(CliMeshIo, ObjModelRoundTripsInDoublePrecision) {
  const TestMesh model = decimalModel();
  const std::string w = bindModel("model.obj", model.obj());
  {
    const ParsedMesh m = parseObj(readFile(deformAtRest(w, "obj")));
    EXPECT_TRUE(sameTo(m.vertices, model.vertices, 1e-15));
    EXPECT_EQ(m.faces, model.faces);
  }
  {
    const ParsedMesh m = parseOff(readFile(deformAtRest(w, "off")));
    EXPECT_TRUE(sameTo(m.vertices, model.vertices, 1e-15));
    EXPECT_EQ(m.faces, model.faces);
  }
  {
    const std::string text = readFile(deformAtRest(w, "ply"));
    EXPECT_NE(text.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos) << text;
    EXPECT_NE(text.find("property list uchar int vertex_indices\n"), std::string::npos) << text;
    const ParsedMesh m = parsePly(text);
    EXPECT_TRUE(sameTo(m.vertices, model.vertices, 1e-15));
    EXPECT_EQ(m.faces, model.faces);
  }
}

TEST_F(CliMeshIo, OffModelRoundTripsInDoublePrecision) {
  const TestMesh model = decimalModel();
  const std::string w = bindModel("model.off", model.off());
  const ParsedMesh m = parseObj(readFile(deformAtRest(w, "obj")));
  EXPECT_TRUE(sameTo(m.vertices, model.vertices, 1e-15));
  EXPECT_EQ(m.faces, model.faces);
}

// .om is written from an OpenMesh PolyMesh with double points and read back the same way:
// binding the written .om as a model reproduces the coordinates and faces.
TEST_F(CliMeshIo, OmRoundTripsInDoublePrecision) {
  TestMesh model = decimalModel();
  model.faces = {{0, 1, 2}, {0, 2, 3, 4}};  // manifold, so a half-edge mesh can hold it
  const std::string w = bindModel("model.obj", model.obj());
  const std::string om = deformAtRest(w, "om");
  const std::string cage = path("cube.obj"), w2 = path("w2.cbw"), back = path("back.obj");
  ASSERT_EQ(run({"bind", cage, om, "-o", w2, "--method", "mvc"}).exitCode, 0);
  const RunResult r = run({"deform", w2, cage, "-o", back});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const ParsedMesh m = parseObj(readFile(back));
  EXPECT_TRUE(sameTo(m.vertices, model.vertices, 1e-15));
  EXPECT_EQ(m.faces, model.faces);
}

TEST_F(CliMeshIo, XyzWithSubnormalAndExponentsIsExact) {
  const std::string w = bindModel("model.xyz", "0.1 0.3 0.7\n3e-1 7E-1 1.0e-1\n0x1.8p-1 0.5 0.5\n");
  const std::vector<Point> got = parseXyz(readFile(deformAtRest(w, "xyz")));
  EXPECT_TRUE(sameTo(got, {{0.1, 0.3, 0.7}, {0.3, 0.7, 0.1}, {0.75, 0.5, 0.5}}, 1e-15));
}

// ---- .obj syntax ---------------------------------------------------------------------------

TEST_F(CliMeshIo, ObjFaceCornerFormsAndRelativeIndices) {
  const TestMesh cube = unitCube();
  std::string text = "# a cube written four ways\nmtllib cube.mtl\no cube\ng all\ns off\nusemtl grey\n";
  for (const Point& p : cube.vertices) {
    std::ostringstream s;
    s << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << " 1.0\n";
    text += s.str();
  }
  text += "vt 0 0\nvn 0 0 1\n";
  for (std::size_t f = 0; f < cube.faces.size(); ++f) {
    const auto& face = cube.faces[f];
    std::ostringstream s;
    s << 'f';
    for (int v : face) {
      switch (f % 4) {
        case 0: s << ' ' << v + 1; break;
        case 1: s << ' ' << v + 1 << "/1"; break;
        case 2: s << ' ' << v + 1 << "//1"; break;
        default: s << ' ' << v - 8 << "/1/1"; break;  // relative: -8 is vertex 0
      }
    }
    text += s.str() + "\n";
  }
  text += "l 1 2\n";
  const std::string cage = input("cube4.obj", text);
  const RunResult info = run({"info", cage});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("vertices: 8"), std::string::npos) << info.describe();
  EXPECT_NE(info.out.find("faces: 12"), std::string::npos) << info.describe();
  EXPECT_NE(info.out.find("valid_cage: true"), std::string::npos) << info.describe();
}

TEST_F(CliMeshIo, UtfByteOrderMarkIsSkipped) {
  for (const std::string name : {"bom.obj", "bom.off"}) {
    const std::string text = name == "bom.obj" ? unitCube().obj() : unitCube().off();
    const std::string cage = input(name, "\xEF\xBB\xBF" + text);
    const RunResult info = run({"info", cage});
    ASSERT_EQ(info.exitCode, 0) << info.describe();
    EXPECT_NE(info.out.find("valid_cage: true"), std::string::npos) << info.describe();
  }
}

// "f 1 2 2" is kept (and then reported degenerate by validation), so `info` sees 13 faces.
TEST_F(CliMeshIo, RepeatedIndexFaceIsKept) {
  TestMesh m = unitCube();
  m.faces.push_back({0, 1, 1});
  const std::string cage = input("repeat.obj", m.obj());
  const RunResult info = run({"info", cage});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("faces: 13"), std::string::npos) << info.describe();
  EXPECT_NE(info.out.find("valid_cage: false"), std::string::npos) << info.describe();
  expectError(run({"bind", cage, insideModel(), "-o", path("w.cbw"), "--method", "mvc"}), 65, cage,
              {"degenerate"});
}

TEST_F(CliMeshIo, ObjUnparsableLineIsNamed) {
  TestMesh m = unitCube();
  std::string text = m.obj();
  text.insert(text.find("f "), "v 1 2\n");  // line 9: two coordinates
  const std::string cage = input("short.obj", text);
  expectError(run({"info", cage}), 65, cage, {"line 9", "cannot parse", "'v 1 2'"});
}

// The lines of stderr that are cagebake warnings.
std::vector<std::string> warningLines(const std::string& err) {
  std::vector<std::string> out;
  for (const std::string& line : splitLines(err))
    if (line.rfind("cagebake: warning: ", 0) == 0) out.push_back(line);
  return out;
}

// Statements cagebake does not use (free-form geometry, unknown keywords) are skipped with one
// warning that counts them and names the first (docs/formats.md "What the OBJ reader skips").
TEST_F(CliMeshIo, ObjUnknownStatementsAreSkippedWithOneWarning) {
  const std::string cage =
      input("curve.obj", unitCube().obj() + "curv 0 1 1 2\nvp 0.5 0.5\ncstype bspline\ndeg 3\nparm u 0 1\nend\nfoo bar\n");
  const RunResult r = run({"info", cage});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto warnings = warningLines(r.err);
  ASSERT_EQ(warnings.size(), 1u) << r.err;
  EXPECT_NE(warnings[0].find(cage + ": skipped 7 statements cagebake does not use (the first on line 21: 'curv 0 1 1 2')"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(r.out.find("vertices: 8"), std::string::npos) << r.out;
  const RunResult quiet = run({"info", cage, "--quiet"});
  EXPECT_EQ(quiet.err, "");
}

// The public dataset's case: an OFF-style count line after the first comment. The model binds,
// with exactly one warning naming line 2, and gives the same weights as without the line.
TEST_F(CliMeshIo, ObjCountLineAfterTheFirstCommentBindsWithOneWarning) {
  const std::string points = xyzText(insideCubePoints());
  std::string plain;
  for (const std::string& line : splitLines(points))
    if (!line.empty()) plain += "v " + line + "\n";
  const std::string clean = input("clean.obj", "# exported\n" + plain);
  const std::string counted = input("counted.obj", "# exported\n" + std::to_string(insideCubePoints().size()) + " 0 0\n" + plain);
  const std::string cage = cubeCage();
  const RunResult a = run({"bind", cage, clean, "-o", path("clean.csv"), "--method", "mvc"});
  ASSERT_EQ(a.exitCode, 0) << a.describe();
  EXPECT_TRUE(warningLines(a.err).empty()) << a.err;
  const RunResult b = run({"bind", cage, counted, "-o", path("counted.csv"), "--method", "mvc"});
  ASSERT_EQ(b.exitCode, 0) << b.describe();
  const auto warnings = warningLines(b.err);
  ASSERT_EQ(warnings.size(), 1u) << b.err;
  EXPECT_NE(warnings[0].find("skipped 1 statement cagebake does not use (line 2: '"), std::string::npos) << warnings[0];
  EXPECT_EQ(readFile(path("counted.csv")), readFile(path("clean.csv")));
}

// What cagebake uses stays strict: a 'v' with a NaN, the wrong count or a word, an 'f' with a
// bad index, and a line of bytes that is not text are errors, never skipped.
TEST_F(CliMeshIo, MalformedStatementsThatCagebakeUsesStayErrors) {
  const std::string cube = unitCube().obj();
  const struct {
    const char* name;
    std::string text;
    std::vector<std::string> phrases;
  } cases[] = {
      {"v_nan.obj", "v 0 nan 0\n" + cube, {"vertex 0 has a non-finite coordinate"}},
      {"v_two.obj", cube + "v 1 2\n", {"line 21", "cannot parse", "'v 1 2'"}},
      {"v_word.obj", cube + "v 1 two 3\n", {"line 21", "cannot parse"}},
      {"f_word.obj", cube + "f 1 2 x\n", {"line 21", "cannot parse", "'f 1 2 x'"}},
      {"f_range.obj", cube + "f 1 2 99\n", {"references vertex 98 but there are only 8 vertices"}},
      {"binary.obj", cube + "\x01\x02 3\n", {"line 21", "cannot parse"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string cage = input(c.name, c.text);
    const RunResult r = run({"info", cage});
    EXPECT_EQ(r.exitCode, 65) << r.describe();
    for (const std::string& phrase : c.phrases) EXPECT_NE(r.err.find(phrase), std::string::npos) << r.err;
  }
}

TEST_F(CliMeshIo, ObjIndexZeroIsOutOfRange) {
  TestMesh m = tetrahedron();
  const std::string cage = input("zero.obj", m.obj() + "f 0 1 2\n");
  expectError(run({"info", cage}), 65, cage, {"face 4 references vertex -1 but there are only 4 vertices"});
}

TEST_F(CliMeshIo, ObjRelativeIndexBeforeFirstVertexIsOutOfRange) {
  const std::string cage = input("rel.obj", tetrahedron().obj() + "f -1 -2 -5\n");
  expectError(run({"info", cage}), 65, cage, {"face 4 references vertex -1", "only 4 vertices"});
}

TEST_F(CliMeshIo, NonFiniteObjCoordinatesAreReported) {
  for (const char* value : {"nan", "inf", "-inf", "1e999", "-1e999"}) {
    const TestMesh cube = unitCube();
    std::string text = cube.obj();
    const std::size_t third = text.find("v ", text.find("v ", text.find("v ") + 1) + 1);  // vertex 2
    text.replace(third, text.find('\n', third) - third, std::string("v 1 ") + value + " 0");
    const std::string cage = input("bad.obj", text);
    expectError(run({"bind", cage, insideModel(), "-o", path("w.cbw"), "--method", "mvc"}), 65, cage,
                {"vertex 2 has a non-finite coordinate"});
  }
}

TEST_F(CliMeshIo, NonFiniteObjModelVertex) {
  TestMesh model = decimalModel();
  model.vertices[1][1] = NAN;
  const std::string text = model.obj();
  const std::string cage = cubeCage(), m = input("model.obj", text);
  expectError(run({"bind", cage, m, "-o", path("w.cbw"), "--method", "mvc"}), 65, m,
              {"vertex 1 has a non-finite coordinate"});
}

TEST_F(CliMeshIo, NonFiniteObjPosedCageVertex) {
  const std::string w = boundWeights("mvc");
  std::string text = unitCube().obj();
  const std::size_t last = text.rfind("v ");
  text.replace(last, text.find('\n', last) - last, "v 0 1 inf");
  const std::string posed = input("posed.obj", text);
  expectError(run({"deform", w, posed, "-o", path("out.obj")}), 65, posed, {"vertex 7 has a non-finite"});
}

// ---- .off syntax ---------------------------------------------------------------------------

// A header that claims ten million faces in a file of a few dozen bytes is refused from the
// counts alone: no allocation, no parse, no wait.
TEST_F(CliMeshIo, OffHeaderClaimingTenMillionFacesIsRefusedFast) {
  const std::string text = "OFF\n4 10000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n";
  const std::string cage = input("huge.off", text);
  const auto start = std::chrono::steady_clock::now();
  const RunResult r = run({"bind", cage, insideModel(), "-o", path("w.cbw"), "--method", "mvc"});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  expectError(r, 65, cage, {"header claims 4 vertices and 10000000 faces",
                               "the file is only " + std::to_string(text.size()) + " bytes"});
  EXPECT_LT(seconds, 5.0);
}

TEST_F(CliMeshIo, OffHeaderClaimingAHugeVertexCountIsRefused) {
  const std::string cage = input("huge.off", "OFF\n4611686018427387904 0 0\n0 0 0\n");
  expectError(run({"info", cage}), 65, cage, {"header claims 4611686018427387904 vertices"});
  const std::string cage2 = input("huge2.off", "OFF\n99999999999999999999999 0 0\n0 0 0\n");
  expectError(run({"info", cage2}), 65, cage2, {"line 2", "cannot parse"});
}

TEST_F(CliMeshIo, TruncatedOffIsRefused) {
  std::string text = unitCube().off();
  text.resize(text.rfind("\n3 ") + 1);  // drop the last face line
  const std::string cage = input("cut.off", text);
  expectError(run({"info", cage}), 65, cage, {"truncated", "12 faces", "after 11"});
}

TEST_F(CliMeshIo, OffVertexWithExtraFieldIsRefused) {
  std::string text = tetrahedron().off();
  text.replace(text.find("\n1 0 0\n"), 7, "\n1 0 0 7\n");
  const std::string cage = input("extra.off", text);
  expectError(run({"info", cage}), 65, cage, {"line 4", "cannot parse", "'1 0 0 7'"});
}

TEST_F(CliMeshIo, OffWithContentAfterTheLastFaceIsRefused) {
  const std::string cage = input("more.off", tetrahedron().off() + "3 0 1 2\n");
  expectError(run({"info", cage}), 65, cage, {"cannot parse", "nothing may follow the last face"});
}

TEST_F(CliMeshIo, ColouredOffIsAccepted) {
  const TestMesh cube = unitCube();
  std::ostringstream s;
  s << "COFF\n# colours per vertex and per face\n8 12 0\n";
  for (const Point& p : cube.vertices) s << p[0] << ' ' << p[1] << ' ' << p[2] << " 0.5 0.5 0.5 1\n";
  for (const auto& f : cube.faces) s << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << " 255 0 0\n";
  const std::string cage = input("coloured.off", s.str());
  const RunResult info = run({"info", cage});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("valid_cage: true"), std::string::npos) << info.describe();
}

TEST_F(CliMeshIo, UnsupportedOffVariantsAreRefused) {
  const std::string st = input("st.off", "STOFF\n1 0 0\n0 0 0 0 0\n");
  expectError(run({"info", st}), 65, st, {"unsupported OFF variant 'STOFF'"});
  const std::string binary = input("binary.off", std::string("OFF BINARY\n\0\0\0\x04", 15) + garbage(200, 3));
  expectError(run({"info", binary}), 65, binary, {"binary OFF is not supported"});
}

// ---- .xyz ----------------------------------------------------------------------------------

TEST_F(CliMeshIo, XyzLineWithFourFieldsIsRefused) {
  const std::string cage = cubeCage(), model = input("model.xyz", "0.5 0.5 0.5\n0.1 0.2 0.3 0.4\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model,
              {"line 2 is not an 'x y z' point"});
}

TEST_F(CliMeshIo, XyzOverflowIsReportedAsNonFinite) {
  const std::string cage = cubeCage(), model = input("model.xyz", "0.5 0.5 0.5\n0.1 1e999 0.3\n");
  expectError(run({"bind", cage, model, "-o", path("w.cbw"), "--method", "mvc"}), 65, model,
              {"vertex 1 has a non-finite coordinate"});
}

// ---- binary garbage ----------------------------------------------------------------------

// Random bytes, line breaks and the letters 'v' and 'f' included: a one-line exit 65, no
// crash, no hang, nothing written.
TEST_F(CliMeshIo, BinaryGarbageObjIsRefused) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const std::string cage = input("garbage.obj", garbage(64 * 1024, seed));
    const RunResult r = run({"bind", cage, insideModel(), "-o", path("w.cbw"), "--method", "mvc"});
    expectError(r, 65, cage, {"cannot parse"});
  }
}

TEST_F(CliMeshIo, BinaryGarbageOffIsRefused) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const std::string cage = input("garbage.off", garbage(64 * 1024, seed));
    expectError(run({"bind", cage, insideModel(), "-o", path("w.cbw"), "--method", "mvc"}), 65, cage,
                {"not a readable .off mesh"});
  }
}

TEST_F(CliMeshIo, BinaryGarbageAfterAValidOffHeaderIsRefused) {
  const std::string cage = input("garbage.off", "OFF\n8 12 0\n" + garbage(4096, 7));
  expectError(run({"info", cage}), 65, cage, {"line 3", "cannot parse"});
}

TEST_F(CliMeshIo, BinaryGarbageAfterObjVerticesIsRefused) {
  const std::string cage = input("garbage.obj", unitCube().obj() + garbage(4096, 9));
  expectError(run({"info", cage}), 65, cage, {"line 21", "cannot parse"});
}

// ---- .stl and .om output ---------------------------------------------------------------------

// Binary STL: 80-byte header, triangle count, 50 bytes per triangle; polygons fan-triangulated
// from their first vertex, corners in float32, unit normals.
TEST_F(CliMeshIo, StlOutputTriangulatesPolygons) {
  const TestMesh model = decimalModel();  // 1 + 2 + 3 = 6 triangles
  const std::string w = bindModel("model.obj", model.obj());
  const std::string data = readFile(deformAtRest(w, "stl"));
  ASSERT_EQ(data.size(), 84u + 50u * 6u);
  EXPECT_NE(data.compare(0, 5, "solid"), 0) << "a binary STL header must not start with 'solid'";
  std::uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  EXPECT_EQ(count, 6u);
  std::size_t t = 0;
  for (const auto& face : model.faces)
    for (std::size_t k = 1; k + 1 < face.size(); ++k, ++t) {
      float f[12];
      std::memcpy(f, data.data() + 84 + 50 * t, sizeof f);
      EXPECT_NEAR(std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), 1.0, 1e-6) << "triangle " << t;
      const int corners[3] = {face[0], face[k], face[k + 1]};
      for (int c = 0; c < 3; ++c)
        for (int i = 0; i < 3; ++i)
          EXPECT_EQ(f[3 + 3 * c + i], static_cast<float>(model.vertices[corners[c]][i]))
              << "triangle " << t << " corner " << c;
    }
  const RunResult info = run({"info", path("out.stl")});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("faces: 6"), std::string::npos) << info.describe();
}

TEST_F(CliMeshIo, OmOutputOfPolygonModelSucceeds) {
  TestMesh model = decimalModel();
  model.faces = {{0, 1, 2}, {0, 2, 3, 4}};
  const std::string w = bindModel("model.obj", model.obj());
  const std::string om = deformAtRest(w, "om");
  const RunResult info = run({"info", om});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_NE(info.out.find("vertices: 7"), std::string::npos) << info.describe();
  EXPECT_NE(info.out.find("faces: 2"), std::string::npos) << info.describe();
}

// Three triangles on one edge: a half-edge mesh cannot hold them. Refused with 73 before
// anything is written; no temporary left behind. The same model writes fine as .obj.
TEST_F(CliMeshIo, OmOutputOfNonManifoldModelIsRefused) {
  TestMesh model = decimalModel();
  model.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const std::string w = bindModel("fin.obj", model.obj());
  const std::string out = path("out.om");
  expectError(run({"deform", w, path("cube.obj"), "-o", out}), 73, out,
              {"cannot be stored as .om", "non-manifold", ".obj"});
  EXPECT_FALSE(fileExists(out));
  deformAtRest(w, "obj");
}

TEST_F(CliMeshIo, OmOutputOfRepeatedVertexFaceIsRefused) {
  TestMesh model = decimalModel();
  model.faces = {{0, 1, 1}};
  const std::string w = bindModel("repeat.obj", model.obj());
  const std::string out = path("out.om");
  expectError(run({"deform", w, path("cube.obj"), "-o", out}), 73, out, {"cannot be stored as .om"});
}

}  // namespace
}  // namespace cagebake_cli_test
