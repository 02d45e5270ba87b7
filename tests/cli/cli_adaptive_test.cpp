// Adaptive (version-2) bakes through the CLI: info lists the levels, bind binds, verify and a
// damaged file fail with the documented one-line errors (synthetic bakes:
// tests/support/synthetic_adaptive_bake.h).
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>

#include "cagebake/grids/weights_file.h"
#include "cli_fixtures.h"
#include "synthetic_adaptive_bake.h"

namespace cagebake_cli_test {
namespace {

class CliAdaptive : public CliTest {
 protected:
  void SetUp() override {
    cagebake::testing::SyntheticAdaptiveSpec spec;
    spec.boxCells = 32;
    bake_ = cagebake::testing::makeSyntheticAdaptiveBake(spec);
    file_ = path("adaptive.vdb");
    bake_.write(file_);
  }
  cagebake::testing::SyntheticAdaptiveBake bake_;
  std::string file_;
};

TEST_F(CliAdaptive, InfoListsTheLevels) {
  const RunResult r = run({"info", file_, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format_version"], 2);
  EXPECT_EQ(j["levels"], 3);
  EXPECT_EQ(j["missing_weight_grids"], 0);
  std::size_t stored = 0;  // every node keeps all its weights here (linear data, none below 1e-9)
  for (const auto& level : bake_.levels) stored += level.nodes.size() * bake_.vertexCount();
  EXPECT_EQ(j["weight_active_voxels"], stored);
  ASSERT_EQ(j["level_samples"].size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(j["level_samples"][k]["level"], k);
    EXPECT_EQ(j["level_samples"][k]["samples"], bake_.levels[std::size_t(k)].nodes.size());
    EXPECT_EQ(j["level_samples"][k]["leaf_cells"], bake_.levels[std::size_t(k)].leaves.size());
    EXPECT_DOUBLE_EQ(j["level_samples"][k]["voxel_size"].get<double>(), std::ldexp(bake_.meta.layout.voxelSize, k));
  }
  const RunResult text = run({"info", file_});
  EXPECT_EQ(text.exitCode, 0) << text.describe();
  EXPECT_NE(text.out.find("levels: 3"), std::string::npos) << text.out;
}

// Points at least 3 voxels inside: the linear data (partition of unity) to float rounding.
TEST_F(CliAdaptive, BindsFromTheLevels) {
  std::vector<Point> points;
  const double a = bake_.spec.margin + 3, e = bake_.spec.margin + bake_.spec.boxCells - 3;
  for (int n = 0; n < 200; ++n) {
    const double t[3] = {std::fmod(n * 0.6180339887, 1.0), std::fmod(n * 0.4142135623, 1.0), std::fmod(n * 0.7320508075, 1.0)};
    const cagebake::Vec3 x = bake_.meta.layout.origin + bake_.meta.layout.voxelSize *
                                 cagebake::Vec3{a + t[0] * (e - a), a + t[1] * (e - a), a + t[2] * (e - a)};
    points.push_back(Point{x.x, x.y, x.z});
  }
  const std::string model = input("deep.xyz", xyzText(points));
  const RunResult r = run({"bind", file_, model, "-o", path("w.cbw"), "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  const cagebake::BoundWeights w = cagebake::readWeightsFile(path("w.cbw"));
  ASSERT_EQ(w.vertexWeights.rows(), points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    std::vector<double> dense(bake_.vertexCount(), 0.0);
    for (auto k = w.vertexWeights.offsets[p]; k < w.vertexWeights.offsets[p + 1]; ++k)
      dense[w.vertexWeights.columns[k]] = w.vertexWeights.values[k];
    const cagebake::Vec3 x{points[p][0], points[p][1], points[p][2]};
    for (std::size_t v = 0; v < dense.size(); ++v) {
      const auto& c = bake_.linear[v];
      EXPECT_NEAR(dense[v], c[0] + c[1] * x.x + c[2] * x.y + c[3] * x.z, 2e-6) << "point " << p << " vertex " << v;
    }
  }
}

TEST_F(CliAdaptive, DamagedFileIsOneLineError) {
  // A level's weight grid missing: written with the grids of the bake less one.
  cagebake::BakeMetadata meta = bake_.meta;
  openvdb::GridPtrVec grids = cagebake::makeAdaptiveBakeGrids(file_, meta.layout, bake_.vertexCount(), bake_.levels, 1e-9);
  for (auto it = grids.begin(); it != grids.end(); ++it)
    if ((*it)->getName() == "w.5_level_2") {
      grids.erase(it);
      break;
    }
  auto sdf = bake_.signedDistance();
  sdf->setName(cagebake::kSignedDistanceGridName);
  cagebake::setGridChecksum(*sdf);
  grids.push_back(sdf);
  meta.formatVersion = cagebake::kBakeFormatVersionAdaptive;
  meta.levels = 3;
  for (const auto& level : bake_.levels) {
    meta.levelSamples.push_back(std::int64_t(level.nodes.size()));
    meta.levelLeaves.push_back(std::int64_t(level.leaves.size()));
  }
  const std::string damaged = path("damaged.vdb");
  cagebake::writeBakeFile(damaged, meta, grids);
  const std::string model = input("one.xyz", xyzText({Point{0.5 * (bake_.meta.cageVertices[0].x + bake_.meta.cageVertices[7].x),
                                                            0.5 * (bake_.meta.cageVertices[0].y + bake_.meta.cageVertices[7].y),
                                                            0.5 * (bake_.meta.cageVertices[0].z + bake_.meta.cageVertices[7].z)}}));
  expectError(run({"bind", damaged, model, "-o", path("w.cbw")}), 65, damaged, {"has no grid 'w.5_level_2'"});
}

// The synthetic data are linear and sum to 1 but are not the cage's coordinates: verify reads
// every level, finds them continuous across the interfaces and a partition of unity, and fails
// linear precision (exit 1), level by level.
TEST_F(CliAdaptive, VerifyChecksEveryLevelOfASyntheticBake) {
  const RunResult r = run({"verify", file_, "--json"});
  ASSERT_EQ(r.exitCode, 1) << r.describe();
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["levels"].size(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(j["levels"][k]["stored_samples"].get<std::size_t>(), bake_.levels[std::size_t(k)].nodes.size()) << "level " << k;
  EXPECT_GT(j["interfaces"]["hanging_nodes"].get<long>(), 0);
  std::map<std::string, bool> passed;
  for (const auto& c : j["checks"]) passed[c["key"].get<std::string>()] = c["passed"].get<bool>();
  EXPECT_TRUE(passed.at("partition_of_unity"));
  EXPECT_TRUE(passed.at("interface_continuity"));
  EXPECT_TRUE(passed.at("runtime_interface_continuity"));
  EXPECT_FALSE(passed.at("linear_precision"));
}

}  // namespace
}  // namespace cagebake_cli_test
