// cagebake export (glTF skins) and deform --cache (point caches) through the CLI
// (docs/export.md): the skin read back with tinygltf and played equals `cagebake deform` of a
// bind with the same K; the point caches equal deform's output to float rounding; exact weight
// sums; bad inputs give the documented exit codes and leave no file.
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

#include "cagebake/export/point_cache.h"
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

using Mat4 = std::array<double, 16>;  // column-major, as glTF

// Accessor element i, component c, as double (normalised integers dequantised).
double component(const tinygltf::Model& m, int accessor, std::size_t i, int c) {
  const tinygltf::Accessor& a = m.accessors[std::size_t(accessor)];
  const tinygltf::BufferView& v = m.bufferViews[std::size_t(a.bufferView)];
  const int n = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
  const int size = tinygltf::GetComponentSizeInBytes(std::uint32_t(a.componentType));
  const std::size_t stride = v.byteStride ? v.byteStride : std::size_t(n * size);
  const unsigned char* p = m.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset + i * stride + std::size_t(c * size);
  switch (a.componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return a.normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t u; std::memcpy(&u, p, 2); return a.normalized ? u / 65535.0 : u; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t u; std::memcpy(&u, p, 4); return u; }
  }
  ADD_FAILURE() << "unexpected component type " << a.componentType;
  return 0.0;
}

tinygltf::Model loadGlb(const std::string& path) {
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, path)) << err;
  return m;
}

// The skinned model at keyframe `frame` of animation 0 (or the rest pose for frame < 0):
// p' = sum_s w_s (J_s IBM_s) p, J_s the joint's world matrix (its parent "cage" has none).
std::vector<Point> playSkin(const tinygltf::Model& m, int frame) {
  const tinygltf::Primitive& prim = m.meshes[0].primitives[0];
  const tinygltf::Skin& skin = m.skins[0];
  const int position = prim.attributes.at("POSITION");
  const std::size_t P = m.accessors[std::size_t(position)].count, V = skin.joints.size();
  std::vector<Point> translation(V);
  for (std::size_t j = 0; j < V; ++j) {
    const tinygltf::Node& n = m.nodes[std::size_t(skin.joints[j])];
    for (int c = 0; c < 3; ++c) translation[j][std::size_t(c)] = n.translation[std::size_t(c)];
  }
  if (frame >= 0)
    for (const tinygltf::AnimationChannel& ch : m.animations[0].channels) {
      const auto j = std::size_t(std::find(skin.joints.begin(), skin.joints.end(), ch.target_node) - skin.joints.begin());
      const int out = m.animations[0].samplers[std::size_t(ch.sampler)].output;
      for (int c = 0; c < 3; ++c) translation[j][std::size_t(c)] = component(m, out, std::size_t(frame), c);
    }
  std::vector<Mat4> joint(V);  // J IBM
  for (std::size_t j = 0; j < V; ++j) {
    Mat4 ibm;
    for (int e = 0; e < 16; ++e) ibm[std::size_t(e)] = component(m, skin.inverseBindMatrices, j, e);
    joint[j] = ibm;  // J = translation: rows 0..2 gain t * (row 3 of IBM)
    for (int col = 0; col < 4; ++col)
      for (int r = 0; r < 3; ++r) joint[j][std::size_t(4 * col + r)] += translation[j][std::size_t(r)] * ibm[std::size_t(4 * col + 3)];
  }
  std::vector<Point> out(P, Point{0, 0, 0});
  for (int set = 0; prim.attributes.count("JOINTS_" + std::to_string(set)); ++set) {
    const int ja = prim.attributes.at("JOINTS_" + std::to_string(set)), wa = prim.attributes.at("WEIGHTS_" + std::to_string(set));
    for (std::size_t p = 0; p < P; ++p) {
      const double x[4] = {component(m, position, p, 0), component(m, position, p, 1), component(m, position, p, 2), 1.0};
      for (int s = 0; s < 4; ++s) {
        const double w = component(m, wa, p, s);
        if (w == 0.0) continue;
        const Mat4& M = joint[std::size_t(component(m, ja, p, s))];
        for (int r = 0; r < 3; ++r)
          out[p][std::size_t(r)] += w * (M[std::size_t(r)] * x[0] + M[std::size_t(4 + r)] * x[1] + M[std::size_t(8 + r)] * x[2] + M[std::size_t(12 + r)] * x[3]);
      }
    }
  }
  return out;
}

double maxDistance(const std::vector<Point>& a, const std::vector<Point>& b) {
  if (a.size() != b.size()) return HUGE_VAL;
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, std::hypot(a[i][0] - b[i][0], a[i][1] - b[i][1], a[i][2] - b[i][2]));
  return d;
}

class CliExport : public CliTest {
 protected:
  void SetUp() override {
    qmvc_ = std::string(sharedDataDir()) + "/qmvc";
    for (const char* name : {"Ogre.obj", "Ogre_Cage.obj", "Ogre_Cage_Deformed.obj"}) haveOgre_ = haveOgre_ && fileExists(qmvc_ + "/" + name);
  }
  // The Ogre's cage baked at 40 (a few seconds), once per test.
  std::string ogreBake() {
    const std::string bake = path("ogre40.vdb");
    if (!fileExists(bake)) {
      EXPECT_EQ(run({"bake", qmvc_ + "/Ogre_Cage.obj", "-o", bake, "--resolution", "40", "--quiet"}).exitCode, 0);
    }
    return bake;
  }
  std::string qmvc_;
  bool haveOgre_ = true;
};

// The bar: the skin as an engine plays it equals cagebake deform of `bind --max-influences K`
// (the same limit) within 1e-5 x diagonal, at the posed cage and at the rest pose. Float
// storage (positions, matrices, weights) costs ~1e-7 x diagonal.
TEST_F(CliExport, PlayedSkinEqualsDeformOfABindWithTheSameK) {
  if (!haveOgre_) GTEST_SKIP() << "shared test data not found: " << qmvc_;
  const std::string bake = ogreBake(), model = qmvc_ + "/Ogre.obj", posed = qmvc_ + "/Ogre_Cage_Deformed.obj";
  ASSERT_EQ(run({"bind", bake, model, "-o", path("full.cbw"), "--quiet"}).exitCode, 0);
  const std::vector<Point> rest = parseObjVertices(readFile(model));
  double diagonal = 0.0;
  {
    const std::vector<Point> cage = parseObjVertices(readFile(qmvc_ + "/Ogre_Cage.obj"));
    Point lo = cage[0], hi = cage[0];
    for (const Point& c : cage)
      for (std::size_t k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], c[k]);
        hi[k] = std::max(hi[k], c[k]);
      }
    diagonal = std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  }
  for (int k : {4, 8}) {
    const std::string K = std::to_string(k), cut = path("k" + K + ".cbw"), glb = path("k" + K + ".glb");
    ASSERT_EQ(run({"bind", bake, model, "-o", cut, "--max-influences", K, "--quiet"}).exitCode, 0);
    ASSERT_EQ(run({"deform", cut, posed, "-o", path("k" + K + ".xyz"), "--quiet"}).exitCode, 0);
    const RunResult r = run({"export", path("full.cbw"), model, "-o", glb, "--max-influences", K, "--poses", posed, "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    const tinygltf::Model m = loadGlb(glb);
    ASSERT_EQ(m.skins.size(), 1u);
    EXPECT_EQ(m.skins[0].joints.size(), 118u);
    const std::vector<Point> deformed = parseXyz(readFile(path("k" + K + ".xyz")));
    const double posedError = maxDistance(playSkin(m, 0), deformed), restError = maxDistance(playSkin(m, -1), rest);
    std::printf("K %d: played skin vs deform of bind --max-influences %d: %.3g x diagonal posed, %.3g at rest\n", k, k,
                posedError / diagonal, restError / diagonal);
    EXPECT_LE(posedError, 1e-5 * diagonal) << "K " << k;
    EXPECT_LE(restError, 1e-6 * diagonal) << "K " << k;
    // The printed cost is the played skin's distance to the full deformation.
    ASSERT_EQ(run({"deform", path("full.cbw"), posed, "-o", path("full.xyz"), "--quiet"}).exitCode, 0);
    const auto j = nlohmann::json::parse(r.out);
    const double played = maxDistance(playSkin(m, 0), parseXyz(readFile(path("full.xyz")))) / diagonal;
    EXPECT_NEAR(j["truncation"]["max_relative"].get<double>(), played, 1e-5);
    EXPECT_LT(j["truncation"]["max_relative"].get<double>(), j["truncation"]["top_k_max_relative"].get<double>());
  }
}

// glTF's rules for every format: weights >= 0 summing to 1 (normalised integers to exactly 255
// or 65535), no joint twice with a non-zero weight, zero slots naming joint 0.
TEST_F(CliExport, WeightsFollowTheGltfQuantisationRules) {
  if (!haveOgre_) GTEST_SKIP() << "shared test data not found: " << qmvc_;
  const std::string bake = ogreBake(), model = qmvc_ + "/Ogre.obj";
  ASSERT_EQ(run({"bind", bake, model, "-o", path("full.cbw"), "--quiet"}).exitCode, 0);
  for (const char* format : {"float", "unorm8", "unorm16"}) {
    const std::string glb = path(std::string(format) + ".glb");
    ASSERT_EQ(run({"export", path("full.cbw"), model, "-o", glb, "--max-influences", "8", "--weights-format", format, "--quiet"}).exitCode, 0);
    const tinygltf::Model m = loadGlb(glb);
    const tinygltf::Primitive& prim = m.meshes[0].primitives[0];
    const double M = std::string(format) == "unorm8" ? 255.0 : 65535.0;
    const std::size_t P = m.accessors[std::size_t(prim.attributes.at("POSITION"))].count;
    for (std::size_t p = 0; p < P; ++p) {
      double sum = 0.0;
      std::vector<int> used;
      for (int set = 0; set < 2; ++set)
        for (int s = 0; s < 4; ++s) {
          const double w = component(m, prim.attributes.at("WEIGHTS_" + std::to_string(set)), p, s);
          const int joint = int(component(m, prim.attributes.at("JOINTS_" + std::to_string(set)), p, s));
          ASSERT_GE(w, 0.0);
          if (w == 0.0) {
            ASSERT_EQ(joint, 0) << "point " << p;
            continue;
          }
          ASSERT_EQ(std::count(used.begin(), used.end(), joint), 0) << "point " << p;
          used.push_back(joint);
          sum += std::string(format) == "float" ? w : std::round(w * M);
        }
      if (std::string(format) == "float") {
        ASSERT_NEAR(sum, 1.0, 1.2e-7) << p;
      } else {
        ASSERT_EQ(sum, M) << p;
      }
    }
  }
}

// --influence-choice: fit and largest write what they say; per-vertex picks, per vertex, the one
// with the smaller error over the poses, so its max error is at most the smaller of the two;
// auto (the default) is bind's rule: the fit on the Ogre (118 >= 4 x 8 cage vertices). The
// reported cost is that of the written (quantised) weights: float rounding, 1e-6 here.
TEST_F(CliExport, InfluenceChoicePerVertexKeepsTheCheaperLimit) {
  if (!haveOgre_) GTEST_SKIP() << "shared test data not found: " << qmvc_;
  const std::string bake = ogreBake(), model = qmvc_ + "/Ogre.obj", posed = qmvc_ + "/Ogre_Cage_Deformed.obj";
  ASSERT_EQ(run({"bind", bake, model, "-o", path("full.cbw"), "--quiet"}).exitCode, 0);
  for (const char* choice : {"fit", "largest", "per-vertex", "auto"}) {
    const RunResult r = run({"export", path("full.cbw"), model, "-o", path("c.glb"), "--max-influences", "8", "--poses", posed,
                             "--influence-choice", choice, "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    const auto j = nlohmann::json::parse(r.out);
    const auto& t = j["truncation"];
    const double fit = t["fit_max_relative"].get<double>(), top = t["top_k_max_relative"].get<double>();
    EXPECT_EQ(j["influence_choice"], choice);
    const double written = t["max_relative"].get<double>();
    if (std::string(choice) == "fit" || std::string(choice) == "auto") {
      EXPECT_NEAR(written, fit, 1e-6);
      EXPECT_EQ(j["influence_choice_used"], "fit");
    } else if (std::string(choice) == "largest") {
      EXPECT_NEAR(written, top, 1e-6);
    } else {
      EXPECT_LE(written, std::min(fit, top) + 1e-6);
    }
  }
}

// PC2 and MDD hold every pose's deformed model, equal to deform -o's output to float rounding.
TEST_F(CliExport, PointCachesHoldDeformsOutputToFloatRounding) {
  const std::string w = boundWeights("green"), cube = cubeCage();
  TestMesh moved = unitCube();
  for (auto& v : moved.vertices) v = {v[0] * 1.2 + 0.1 * v[1], v[1] + 0.3 * v[0] * v[2], v[2] * 0.8};
  const std::string posed = input("posed.obj", moved.obj());
  std::vector<std::vector<Point>> expected;
  for (const std::string& pose : {cube, posed, cube}) {
    ASSERT_EQ(run({"deform", w, pose, "-o", path("one.xyz"), "--quiet"}).exitCode, 0);
    expected.push_back(parseXyz(readFile(path("one.xyz"))));
  }
  for (const char* ext : {"pc2", "mdd"}) {
    const std::string cache = path(std::string("out.") + ext);
    const RunResult r = run({"deform", w, cube, posed, cube, "--cache", cache, "--fps", "30", "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.describe();
    cagebake::PointCacheFormat format;
    ASSERT_TRUE(cagebake::pointCacheFormatOf(cache, format));
    const auto frames = cagebake::readPointCache(cache, format);
    ASSERT_EQ(frames.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      ASSERT_EQ(frames[k].size(), expected[k].size());
      for (std::size_t p = 0; p < frames[k].size(); ++p)
        for (int c = 0; c < 3; ++c) {
          const double e = expected[k][p][std::size_t(c)];
          EXPECT_EQ(frames[k][p][c], double(float(e))) << ext << " frame " << k << " point " << p;
        }
    }
    if (std::string(ext) == "mdd") {  // big-endian times k / fps after the two counts
      const std::string bytes = readFile(cache);
      const unsigned char t1[4] = {std::uint8_t(bytes[12]), std::uint8_t(bytes[13]), std::uint8_t(bytes[14]), std::uint8_t(bytes[15])};
      const std::uint32_t bits = std::uint32_t(t1[0]) << 24 | std::uint32_t(t1[1]) << 16 | std::uint32_t(t1[2]) << 8 | t1[3];
      float t;
      std::memcpy(&t, &bits, 4);
      EXPECT_EQ(t, float(1.0 / 30.0));
    }
  }
}

TEST_F(CliExport, BadInputsGiveTheDocumentedCodesAndNoFile) {
  const std::string w = boundWeights("mvc"), model = insideModel(), cube = cubeCage();
  // A model with another vertex count than the weights.
  const std::string fewer = input("fewer.xyz", "0.5 0.5 0.5\n0.25 0.5 0.5\n");
  expectError(run({"export", w, fewer, "-o", path("a.glb")}), 65, fewer, {"vertices"});
  // A pose of another cage.
  const std::string tet = input("tet.obj", tetrahedron().obj());
  expectError(run({"export", w, model, "-o", path("a.glb"), "--poses", cube, tet}), 65, tet, {"vertices"});
  expectError(run({"deform", w, cube, tet, "--cache", path("a.pc2")}), 65, tet, {"vertices"});
  // K out of range, bad output names, -o with several poses.
  expectError(run({"export", w, model, "-o", path("a.glb"), "--max-influences", "0"}), 64, "--max-influences", {"1..64"});
  expectError(run({"export", w, model, "-o", path("a.glb"), "--max-influences", "65"}), 64, "--max-influences", {"1..64"});
  expectError(run({"export", w, model, "-o", path("a.fbx")}), 64, "a.fbx", {".glb or .gltf"});
  expectError(run({"deform", w, cube, "--cache", path("a.abc")}), 64, "a.abc", {".pc2 or .mdd"});
  expectError(run({"deform", w, cube, cube, "-o", path("a.obj")}), 64, "", {"--cache"});
  // Unwritable outputs.
  expectError(run({"export", w, model, "-o", path("missing/a.glb")}), 73, "missing/a.glb", {});
  expectError(run({"deform", w, cube, "--cache", path("missing/a.mdd")}), 73, "missing/a.mdd", {});
  // What a skin cannot represent points to the point cache.
  const RunResult green = run({"export", boundWeights("green"), model, "-o", path("g.glb")});
  expectError(green, 65, "green.cbw", {"Green coordinates"});
  EXPECT_NE(green.err.find("--cache"), std::string::npos) << green.err;
}

// Mean value coordinates go negative in the Ogre's non-convex cage: refused, pointing to the cache.
TEST_F(CliExport, NegativeMeanValueWeightsAreRefused) {
  if (!haveOgre_) GTEST_SKIP() << "shared test data not found: " << qmvc_;
  const std::string w = path("mvc.cbw"), model = qmvc_ + "/Ogre.obj";
  ASSERT_EQ(run({"bind", qmvc_ + "/Ogre_Cage.obj", model, "-o", w, "--method", "mvc", "--quiet"}).exitCode, 0);
  const RunResult r = run({"export", w, model, "-o", path("o.glb")});
  expectError(r, 65, w, {"below -1e-06", "skin cannot represent"});
  EXPECT_NE(r.err.find("--cache out.pc2"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace cagebake_cli_test
