// The harmonic runtime through the CLI: bind BAKE.vdb MODEL (no solve), the outside policies,
// --max-influences, rebinding an edited model, thread-count determinism, deform's fingerprint
// refusals with harmonic weights, info on a bake, damaged bakes, and the Ogre.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/influence_limit.h"
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliRuntime : public CliTest {
 protected:
  // The unit cube baked at a small resolution (one bake per test, a fraction of a second).
  std::string cubeBake() {
    const std::string out = path("cube.vdb");
    if (!fileExists(out)) {
      const RunResult r = runCagebake({"bake", cubeCage(), "-o", out, "--resolution", "20", "--quiet"});
      EXPECT_EQ(r.exitCode, 0) << r.describe();
    }
    return out;
  }
  // Inside points plus two outside ones (indices 3 and 5).
  std::string mixedModel() {
    std::vector<Point> points = insideCubePoints();
    points.insert(points.begin() + 3, Point{1.7, 0.5, 0.5});
    points.insert(points.begin() + 5, Point{-0.25, 0.3, 2.0});
    return input("mixed.xyz", xyzText(points));
  }
  static nlohmann::json json(const RunResult& r) { return nlohmann::json::parse(r.out); }
};

bool sameRow(const cagebake::SparseRows& a, std::size_t pa, const cagebake::SparseRows& b, std::size_t pb) {
  const auto na = a.offsets[pa + 1] - a.offsets[pa];
  if (na != b.offsets[pb + 1] - b.offsets[pb]) return false;
  return std::memcmp(a.columns.data() + a.offsets[pa], b.columns.data() + b.offsets[pb], na * 4) == 0 &&
         std::memcmp(a.values.data() + a.offsets[pa], b.values.data() + b.offsets[pb], na * 8) == 0;
}

TEST_F(CliRuntime, BindFromBakeThenDeform) {
  const std::string bake = cubeBake(), w = path("h.cbw");
  const RunResult r = run({"bind", bake, insideModel(), "-o", w, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(r.err, "");
  const auto j = json(r);
  EXPECT_EQ(j["command"], "bind");
  EXPECT_EQ(j["method"], "harmonic");
  EXPECT_EQ(j["outside_policy"], "nearest");
  EXPECT_EQ(j["points"], insideCubePoints().size());
  EXPECT_EQ(j["points_outside"], 0);
  EXPECT_EQ(j["cage_vertices"], 8);
  EXPECT_LE(j["max_unity_error"].get<double>(), 1e-12);
  EXPECT_LE(j["max_linear_error_relative"].get<double>(), 1e-5);

  const cagebake::BoundWeights bound = cagebake::readWeightsFile(w);
  EXPECT_EQ(bound.method, cagebake::WeightMethod::Harmonic);
  const RunResult info = run({"info", w, "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.describe();
  EXPECT_EQ(json(info)["method"], "harmonic");
  EXPECT_EQ(json(info)["cage_fingerprint"], j["cage_fingerprint"]);
  const RunResult verify = run({"verify", w, "--json"});
  EXPECT_EQ(verify.exitCode, 0) << verify.describe();
  EXPECT_EQ(json(verify)["max_linear_error_threshold"], 1e-4);

  // Rest pose: exactly the model (displacement form).
  const RunResult rest = run({"deform", w, cubeCage(), "-o", path("rest.xyz")});
  ASSERT_EQ(rest.exitCode, 0) << rest.describe();
  EXPECT_EQ(maxDifference(parseXyz(readFile(path("rest.xyz"))), insideCubePoints()), 0.0);
  // An affine pose (a stretched, sheared cube): the points follow to linear precision.
  TestMesh posed = unitCube();
  auto affine = [](const Point& p) { return Point{2 * p[0] + 0.5 * p[1] + 1, p[1] - 0.25 * p[2], 0.5 * p[2] + 3}; };
  for (Point& v : posed.vertices) v = affine(v);
  const RunResult moved = run({"deform", w, input("posed.obj", posed.obj()), "-o", path("moved.xyz")});
  ASSERT_EQ(moved.exitCode, 0) << moved.describe();
  std::vector<Point> expected;
  for (const Point& p : insideCubePoints()) expected.push_back(affine(p));
  EXPECT_LE(maxDifference(parseXyz(readFile(path("moved.xyz"))), expected), 1e-5);
}

TEST_F(CliRuntime, OutsideNearestIsTheDefaultAndWarns) {
  const std::string bake = cubeBake(), w = path("h.cbw");
  const RunResult r = run({"bind", bake, mixedModel(), "-o", w, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.err.find("cagebake: warning: "), std::string::npos);
  EXPECT_NE(r.err.find("2 points outside the cage got the weights of the nearest inside sample (--outside nearest)"),
            std::string::npos)
      << r.err;
  const auto j = json(r);
  EXPECT_EQ(j["points_outside"], 2);
  EXPECT_EQ(j["points_extended"], 2);
  const cagebake::BoundWeights bound = cagebake::readWeightsFile(w);
  for (std::size_t p = 0; p < bound.pointFlags.size(); ++p)
    EXPECT_EQ(bound.pointFlags[p] & cagebake::kPointExtended, (p == 3 || p == 5) ? cagebake::kPointExtended : 0) << p;
  // Quiet: no warning.
  const RunResult quiet = run({"bind", bake, mixedModel(), "-o", w, "--quiet"});
  ASSERT_EQ(quiet.exitCode, 0);
  EXPECT_EQ(quiet.err, "");
}

TEST_F(CliRuntime, OutsideErrorNamesTheFirstPoint) {
  const std::string bake = cubeBake(), model = mixedModel();
  expectError(run({"bind", bake, model, "-o", path("h.cbw"), "--outside", "error"}), 65, model,
              {"model point 3 ", "outside the cage", "2 points are"});
  EXPECT_FALSE(fileExists(path("h.cbw")));
}

TEST_F(CliRuntime, OutsideMvcGivesMeanValueCoordinatesThere) {
  const std::string bake = cubeBake(), model = mixedModel(), w = path("h.cbw"), m = path("m.cbw");
  const RunResult r = run({"bind", bake, model, "-o", w, "--outside", "mvc", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.err.find("2 points outside the cage got mean value coordinates (--outside mvc)"), std::string::npos) << r.err;
  EXPECT_EQ(json(r)["outside_policy"], "mvc");
  ASSERT_EQ(run({"bind", cubeCage(), model, "-o", m, "--method", "mvc", "--quiet"}).exitCode, 0);
  const cagebake::BoundWeights h = cagebake::readWeightsFile(w), mvc = cagebake::readWeightsFile(m);
  for (std::size_t p : {3, 5}) {
    ASSERT_EQ(h.vertexWeights.offsets[p + 1] - h.vertexWeights.offsets[p], 8u);
    for (int k = 0; k < 8; ++k)
      EXPECT_NEAR(h.vertexWeights.values[h.vertexWeights.offsets[p] + k], mvc.vertexWeights.values[mvc.vertexWeights.offsets[p] + k], 1e-14);
  }
  // Mean value coordinates reproduce the outside points too: the whole file is linearly precise.
  EXPECT_LE(json(r)["max_linear_error_relative"].get<double>(), 1e-5);
}

// --outside mvc rows are limited by the same --influence-choice as the harmonic rows: the rows of
// limitInfluences on the full mean value rows (fit, largest; auto on this 8-vertex cage at K = 3
// is largest: 8 < 4 x 3).
TEST_F(CliRuntime, OutsideMvcRowsAreLimitedByTheSameChoice) {
  const std::string bake = cubeBake(), model = mixedModel(), m = path("m.cbw");
  ASSERT_EQ(run({"bind", cubeCage(), model, "-o", m, "--method", "mvc", "--quiet"}).exitCode, 0);
  const cagebake::BoundWeights mvc = cagebake::readWeightsFile(m);
  for (const char* choice : {"fit", "largest", "auto"}) {
    const std::string w = path(std::string("h_") + choice + ".cbw");
    const RunResult r = run({"bind", bake, model, "-o", w, "--outside", "mvc", "--max-influences", "3", "--influence-choice",
                             choice, "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    const bool fit = std::string(choice) == "fit";
    EXPECT_EQ(json(r)["influence_choice_used"], fit ? "fit" : "largest") << choice;
    const cagebake::SparseRows want =
        cagebake::limitInfluences(mvc, 3, fit ? cagebake::InfluenceChoice::Fit : cagebake::InfluenceChoice::Largest);
    const cagebake::BoundWeights h = cagebake::readWeightsFile(w);
    for (std::size_t p : {3, 5}) {
      ASSERT_EQ(h.vertexWeights.offsets[p + 1] - h.vertexWeights.offsets[p], want.offsets[p + 1] - want.offsets[p]) << choice;
      ASSERT_LE(want.offsets[p + 1] - want.offsets[p], 3u);
      for (auto k = want.offsets[p]; k < want.offsets[p + 1]; ++k) {
        const auto e = h.vertexWeights.offsets[p] + (k - want.offsets[p]);
        EXPECT_EQ(h.vertexWeights.columns[e], want.columns[k]) << choice << " point " << p;
        EXPECT_NEAR(h.vertexWeights.values[e], want.values[k], 1e-12) << choice << " point " << p;
      }
    }
  }
}

TEST_F(CliRuntime, MaxInfluences) {
  const std::string bake = cubeBake(), w = path("h.cbw");
  const RunResult r = run({"bind", bake, mixedModel(), "-o", w, "--max-influences", "3", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_EQ(json(r)["max_influences"], 3);
  const cagebake::BoundWeights bound = cagebake::readWeightsFile(w);
  for (std::size_t p = 0; p < bound.model.points.size(); ++p) {
    EXPECT_LE(bound.vertexWeights.offsets[p + 1] - bound.vertexWeights.offsets[p], 3u);
    double sum = 0.0;
    for (auto k = bound.vertexWeights.offsets[p]; k < bound.vertexWeights.offsets[p + 1]; ++k) sum += bound.vertexWeights.values[k];
    EXPECT_NEAR(sum, 1.0, 1e-14);
  }
  // Rest pose stays exact however few influences are kept.
  ASSERT_EQ(run({"deform", w, cubeCage(), "-o", path("rest.xyz")}).exitCode, 0);
  EXPECT_EQ(maxDifference(parseXyz(readFile(path("rest.xyz"))), parseXyz(readFile(path("mixed.xyz")))), 0.0);
}

TEST_F(CliRuntime, UsageErrors) {
  const std::string bake = cubeBake(), model = insideModel(), out = path("h.cbw");
  expectError(run({"bind", bake, model, "-o", out, "--max-influences", "0"}), 64, "--max-influences", {"at least 1"});
  expectError(run({"bind", bake, model, "-o", out, "--outside", "extend"}), 64, "--outside", {"error, nearest or mvc"});
  expectError(run({"bind", bake, model, "-o", out, "--method", "mvc"}), 64, "--method", {"harmonic"});
  expectError(run({"bind", bake, model, "-o", out, "--outside", "sideways"}), 64, "", {"--outside"});
  expectError(run({"bind", cubeCage(), model, "-o", out, "--method", "mvc", "--max-influences", "4"}), 64,
              "--max-influences", {"harmonic bake"});
  expectError(run({"bind", cubeCage(), model, "-o", out, "--method", "green", "--outside", "nearest"}), 64, "--outside",
              {"harmonic bake"});
}

TEST_F(CliRuntime, RebindAnEditedModelKeepsUnchangedWeightsBitwise) {
  const std::string bake = cubeBake();
  std::vector<Point> model = cubeGridPoints(9);  // 729 points
  model.push_back({1.5, 0.5, 0.5});              // one outside
  const RunResult a = run({"bind", bake, input("a.xyz", xyzText(model)), "-o", path("a.cbw"), "--quiet"});
  ASSERT_EQ(a.exitCode, 0) << a.describe();
  // The edit: every 5th vertex removed, every 11th moved, new vertices added in between.
  std::vector<Point> edited;
  std::vector<long> origin;
  for (std::size_t p = 0; p < model.size(); ++p) {
    if (p % 5 == 0) continue;
    Point q = model[p];
    if (p % 11 == 0) q[0] += 1e-3;
    edited.push_back(q);
    origin.push_back(p % 11 == 0 ? -1 : long(p));
    if (p % 17 == 0) {
      edited.push_back({0.3, 0.4 + 1e-4 * double(p), 0.5});
      origin.push_back(-1);
    }
  }
  const RunResult b = run({"bind", bake, input("b.xyz", xyzText(edited)), "-o", path("b.cbw"), "--quiet"});
  ASSERT_EQ(b.exitCode, 0) << b.describe();
  const cagebake::BoundWeights wa = cagebake::readWeightsFile(path("a.cbw")), wb = cagebake::readWeightsFile(path("b.cbw"));
  std::size_t same = 0;
  for (std::size_t q = 0; q < edited.size(); ++q)
    if (origin[q] >= 0) {
      ASSERT_TRUE(sameRow(wa.vertexWeights, std::size_t(origin[q]), wb.vertexWeights, q)) << "vertex " << origin[q];
      ++same;
    }
  EXPECT_GT(same, 500u);
}

TEST_F(CliRuntime, ThreadCountDoesNotChangeTheFile) {
  const std::string bake = cubeBake(), model = input("grid.xyz", xyzText(cubeGridPoints(12)));
  ASSERT_EQ(run({"bind", bake, model, "-o", path("t1.cbw"), "--threads", "1", "--quiet"}).exitCode, 0);
  ASSERT_EQ(run({"bind", bake, model, "-o", path("t2.cbw"), "--threads", "2", "--quiet"}).exitCode, 0);
  EXPECT_EQ(readFile(path("t1.cbw")), readFile(path("t2.cbw")));
}

TEST_F(CliRuntime, DeformRefusesAnotherCageTopology) {
  const std::string bake = cubeBake(), w = path("h.cbw");
  ASSERT_EQ(run({"bind", bake, insideModel(), "-o", w, "--quiet"}).exitCode, 0);
  // The same triangles in another order are the same topology (posed_cage.h): they deform, to
  // the same bytes as the rest order.
  TestMesh reordered = unitCube();
  std::swap(reordered.faces[0], reordered.faces[5]);
  ASSERT_EQ(run({"deform", w, input("reordered.obj", reordered.obj()), "-o", path("r.xyz")}).exitCode, 0);
  ASSERT_EQ(run({"deform", w, cubeCage(), "-o", path("c.xyz")}).exitCode, 0);
  EXPECT_EQ(readFile(path("r.xyz")), readFile(path("c.xyz")));
  TestMesh other = unitCube();
  std::reverse(other.faces[0].begin(), other.faces[0].end());  // one triangle inside out: another topology
  expectError(run({"deform", w, input("other.obj", other.obj()), "-o", path("o.xyz")}), 65, "other.obj",
              {"topology differs"});
  expectError(run({"deform", w, input("tet.obj", tetrahedron().obj()), "-o", path("o.xyz")}), 65, "tet.obj",
              {"4 vertices", "8"});
  // A damaged rest cage in the weights file is refused by its fingerprint.
  cagebake::BoundWeights bound = cagebake::readWeightsFile(w);
  bound.cageVertices[0].x += 1e-9;
  cagebake::writeWeightsFile(path("moved.cbw"), bound);
  expectError(run({"deform", path("moved.cbw"), cubeCage(), "-o", path("o.xyz")}), 65, "moved.cbw", {"fingerprint"});
}

TEST_F(CliRuntime, InfoDescribesABake) {
  const std::string bake = cubeBake();
  const RunResult r = run({"info", bake, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto j = json(r);
  EXPECT_EQ(j["kind"], "bake");
  EXPECT_EQ(j["file"], bake);
  EXPECT_EQ(j["format"], "cagebake-harmonic-bake");
  EXPECT_EQ(j["format_version"], 1);
  EXPECT_EQ(j["method"], "harmonic");
  EXPECT_EQ(j["cage_vertices"], 8);
  EXPECT_EQ(j["cage_triangles"], 12);
  EXPECT_EQ(j["resolution"], 20);
  EXPECT_EQ(j["grids"], 9);
  EXPECT_EQ(j["missing_weight_grids"], 0);
  EXPECT_EQ(j["has_signed_distance"], true);
  EXPECT_GT(j["weight_active_voxels"].get<long>(), 8 * 20 * 20 * 20);
  const RunResult cage = run({"info", cubeCage(), "--json"});
  EXPECT_EQ(j["cage_fingerprint"], json(cage)["cage_fingerprint"]);
  EXPECT_EQ(j["topology_fingerprint"], json(cage)["topology_fingerprint"]);
  // Human form: key: value lines.
  const RunResult human = run({"info", bake});
  ASSERT_EQ(human.exitCode, 0);
  EXPECT_NE(human.out.find("kind: bake\n"), std::string::npos) << human.out;
}

TEST_F(CliRuntime, DamagedOrMissingBake) {
  const std::string bake = cubeBake();
  const std::string bytes = readFile(bake);
  const std::string cut = input("cut.vdb", bytes.substr(0, bytes.size() / 2));
  expectError(run({"bind", cut, insideModel(), "-o", path("h.cbw")}), 65, "cut.vdb", {});
  expectError(run({"info", cut}), 65, "cut.vdb", {});
  expectError(run({"bind", path("none.vdb"), insideModel(), "-o", path("h.cbw")}), 66, "none.vdb", {});
  // A bake is recognised by its magic, whatever its name.
  const std::string renamed = input("renamed.bin", bytes);
  const RunResult r = run({"bind", renamed, insideModel(), "-o", path("h.cbw"), "--quiet"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

TEST_F(CliRuntime, OgreFromASmallBake) {
  const std::string qmvc = std::string(sharedDataDir()) + "/qmvc";
  for (const char* name : {"Ogre.obj", "Ogre_Cage.obj", "Ogre_Cage_Deformed.obj"})
    if (!fileExists(qmvc + "/" + name)) GTEST_SKIP() << "shared test data not found: " << qmvc;
  const std::string bake = path("ogre.vdb"), w = path("ogre.cbw");
  ASSERT_EQ(run({"bake", qmvc + "/Ogre_Cage.obj", "-o", bake, "--resolution", "40", "--quiet"}).exitCode, 0);
  const RunResult r = run({"bind", bake, qmvc + "/Ogre.obj", "-o", w, "--max-influences", "16", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const auto j = json(r);
  EXPECT_EQ(j["points"], 26155);
  EXPECT_EQ(j["points_outside"], 90);  // the same 90 vertices as Green's winding number
  EXPECT_LE(j["vertex_weight_nonzeros"].get<long>(), 16 * 26155);  // at most 16 per vertex
  // Vertices within 2 voxels of the cage have fewer (the hats of their faces and few interior
  // rows; at 40 most of the Ogre's limbs are thinner than the 8-voxel line, which then ends on
  // the opposite wall's hats): 12.2 per vertex on average at 40.
  EXPECT_GT(j["vertex_weight_nonzeros"].get<long>(), 11 * 26155);
  const RunResult posed = run({"deform", w, qmvc + "/Ogre_Cage_Deformed.obj", "-o", path("posed.obj")});
  ASSERT_EQ(posed.exitCode, 0) << posed.describe();
  const std::vector<Point> model = parseObjVertices(readFile(qmvc + "/Ogre.obj"));
  const std::vector<Point> moved = parseObjVertices(readFile(path("posed.obj")));
  ASSERT_EQ(moved.size(), model.size());
  EXPECT_GT(maxDifference(moved, model), 1.0);
  ASSERT_EQ(run({"deform", w, qmvc + "/Ogre_Cage.obj", "-o", path("rest.xyz")}).exitCode, 0);
  EXPECT_EQ(maxDifference(parseXyz(readFile(path("rest.xyz"))), model), 0.0);
}

// A box 1000 x 1 x 1 turned off the axes (0.064 voxel thick at 64): its band extrapolates far
// near the inside points (trilinear weights -1.14 .. 1.15 at this point, and bind warned); bind
// now blends the exact hat values of the two walls across the rod (it is thinner than the
// 2-voxel blend everywhere), so the weights are in [0, 1] and there is no warning. A flat
// bipyramid (200 rim vertices of radius 0.5, apexes +-0.01) at 64 did the same (-26.8 .. 25.1,
// walk on spheres 0 .. 0.6) until the wall pass: the weights there are now 0.045 / 0.029 on the
// apexes, as walk on spheres gives, and bind does not warn.
TEST_F(CliRuntime, BindKeepsWeightsInsideThinPartsInTheUnitInterval) {
  TestMesh box;
  box.vertices = {{0, 0, 0},
                  {0.58475076390053959, -0.70587894221168512, 0.39975175179084343},
                  {-0.13514279415585051, -0.93027643551669581, 1.0565614883716425},
                  {-0.7198935580563901, -0.22439749330501069, 0.65680973658079911},
                  {-373.9248710458379, -671.84870613891951, -639.37430889332211},
                  {-373.34012028193735, -672.55458508113122, -638.97455714153125},
                  {-374.06001383999376, -672.77898257443621, -638.31774740495041},
                  {-374.64476460389432, -672.0731036322245, -638.71749915674127}};
  box.faces = {{3, 2, 1}, {3, 1, 0}, {4, 5, 6}, {4, 6, 7}, {0, 4, 7}, {0, 7, 3},
               {2, 6, 5}, {2, 5, 1}, {1, 5, 4}, {1, 4, 0}, {3, 7, 6}, {3, 6, 2}};
  const std::string rod = input("rod.obj", box.obj()), rodBake = path("rod.vdb");
  ASSERT_EQ(run({"bake", rod, "-o", rodBake, "--resolution", "64", "--quiet"}).exitCode, 0);
  const std::string inRod = input("in_rod.xyz", "-370.73063549079262 -665.0876387261842 -632.04176567476134\n");
  const RunResult wild = run({"bind", rodBake, inRod, "-o", path("in_rod.csv")});
  ASSERT_EQ(wild.exitCode, 0) << wild.describe();
  EXPECT_EQ(wild.err.find("outside [-0.5, 1.5]"), std::string::npos) << wild.err;
  {
    const std::string text = readFile(path("in_rod.csv"));
    const char* at = text.c_str() + text.find('\n') + 1;
    double w = 0.0, sum = 0.0;
    int n = 0, used = 0;
    while (std::sscanf(at, "%lf%n", &w, &used) == 1) {
      EXPECT_GE(w, 0.0);
      EXPECT_LE(w, 1.0);
      sum += w, ++n, at += used;
      if (*at == ',') ++at;
    }
    EXPECT_EQ(n, 8) << text;
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }

  const auto bipyramid = [](double h) {
    TestMesh m;
    const int n = 200;
    m.vertices.push_back({0.0, 0.0, h});
    m.vertices.push_back({0.0, 0.0, -h});
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / n;
      m.vertices.push_back({0.5 * std::cos(a), 0.5 * std::sin(a), 0.0});
    }
    for (int k = 0; k < n; ++k) {
      const int p = 2 + k, q = 2 + (k + 1) % n;
      m.faces.push_back({0, p, q});
      m.faces.push_back({1, q, p});
    }
    return m;
  };
  const std::string thin = input("thin.obj", bipyramid(0.01).obj()), thinBake = path("thin.vdb");
  ASSERT_EQ(run({"bake", thin, "-o", thinBake, "--resolution", "64", "--quiet"}).exitCode, 0);
  const std::string point = input("point.xyz", "0.4284634 -0.1752263 0.0001582\n"), csv = path("point.csv");
  const RunResult tame = run({"bind", thinBake, point, "-o", csv});
  ASSERT_EQ(tame.exitCode, 0) << tame.describe();
  EXPECT_EQ(tame.err.find("outside [-0.5, 1.5]"), std::string::npos) << tame.err;
  // Walk on spheres (1e5 walks, standard error <= 7e-4): 0.045 and 0.029 on the two apexes.
  const std::string rows = readFile(csv);
  const std::size_t line = rows.find('\n');
  ASSERT_NE(line, std::string::npos);
  double w0 = 0.0, w1 = 0.0;
  ASSERT_EQ(std::sscanf(rows.c_str() + line + 1, "%lf,%lf", &w0, &w1), 2) << rows.substr(0, 200);
  EXPECT_NEAR(w0, 0.045, 5e-3);
  EXPECT_NEAR(w1, 0.029, 5e-3);
}

}  // namespace
}  // namespace cagebake_cli_test
