// Adaptive bakes, format version 2 (grids/adaptive_bake_file_vdb.h, runtime/bake_levels.h): a
// synthetic graded layout written and read back holds exactly what was written, sampling by the
// runtime rule reproduces linear data to float rounding and the conforming field exactly, is
// continuous across level interfaces, binds, and damaged files are refused with one-line errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>

#include "cagebake/grids/adaptive_bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "../../runtime/src/surface_blend.h"  // detail::addTrilinearWeights: version 1's sampling
#include "runtime_test_bake.h"
#include "synthetic_adaptive_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::SyntheticAdaptiveBake;
using testing::SyntheticAdaptiveSpec;

std::string tempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/cagebake_av2_" + std::to_string(::getpid()) + "_" + name;
}

// Removes the file when the test ends, also when an assertion returns early.
struct RemoveOnExit {
  std::string path;
  ~RemoveOnExit() { std::remove(path.c_str()); }
};

struct Written {
  SyntheticAdaptiveBake bake;
  std::string path;
  HarmonicBakeFile file;
};

Written writeAndOpen(const SyntheticAdaptiveSpec& spec, const std::string& name) {
  SyntheticAdaptiveBake bake = testing::makeSyntheticAdaptiveBake(spec);
  const std::string path = tempPath(name + ".vdb");
  bake.write(path);
  HarmonicBakeFile file = HarmonicBakeFile::open(path);
  return {std::move(bake), path, std::move(file)};
}

Vec3 world(const SyntheticAdaptiveBake& b, double i, double j, double k) {
  return b.meta.layout.origin + b.meta.layout.voxelSize * Vec3{i, j, k};
}

double linearAt(const SyntheticAdaptiveBake& b, std::size_t v, const Vec3& x) {
  const auto& c = b.linear[v];
  return c[0] + c[1] * x.x + c[2] * x.y + c[3] * x.z;
}

SyntheticAdaptiveSpec spec3(bool random = false) {
  SyntheticAdaptiveSpec s;
  s.random = random;
  return s;
}

TEST(AdaptiveBakeFile, LayoutIsGradedAndBalanced) {
  for (int levels : {2, 3}) {
    SyntheticAdaptiveSpec s = spec3();
    s.levels = levels;
    const SyntheticAdaptiveBake b = testing::makeSyntheticAdaptiveBake(s);
    EXPECT_TRUE(b.balanced()) << levels << " levels";
    for (int l = 0; l < levels; ++l) EXPECT_GT(b.levels[std::size_t(l)].leaves.size(), 0u) << "level " << l;
  }
}

TEST(AdaptiveBakeFile, ReadsBackExactlyWhatWasWritten) {
  const Written w = writeAndOpen(spec3(true), "exact");
  const RemoveOnExit cleanup{w.path};
  const BakeSamples& s = w.file.samples();
  const BakeMetadata& m = w.file.metadata();
  const std::size_t V = w.bake.vertexCount();
  ASSERT_EQ(m.formatVersion, 2);
  ASSERT_EQ(m.levels, 3);
  ASSERT_EQ(s.coarseLevels.size(), 2u);
  ASSERT_EQ(w.file.stats().levelSamples.size(), 3u);
  EXPECT_EQ(w.file.stats().weightGrids, 3 * V);
  EXPECT_EQ(w.file.stats().otherGrids, 0u);
  for (int l = 0; l < 3; ++l) {
    const AdaptiveBakeLevel& level = w.bake.levels[std::size_t(l)];
    EXPECT_EQ(m.levelSamples[std::size_t(l)], std::int64_t(level.nodes.size()));
    EXPECT_EQ(m.levelLeaves[std::size_t(l)], std::int64_t(level.leaves.size()));
    EXPECT_EQ(w.file.stats().levelSamples[std::size_t(l)], level.nodes.size());
    for (std::size_t n = 0; n < level.nodes.size(); ++n) {
      const auto& p = level.nodes[n];
      const std::int64_t row = l == 0 ? s.rowAt(p[0], p[1], p[2]) : s.coarseLevels[std::size_t(l - 1)].rowAt(p[0], p[1], p[2]);
      ASSERT_GE(row, 0) << "level " << l << " node " << n;
      const float* stored = l == 0 ? s.weights(row) : s.coarseLevels[std::size_t(l - 1)].weights(row);
      for (std::size_t v = 0; v < V; ++v) ASSERT_EQ(stored[v], level.values[v * level.nodes.size() + n]) << l << " " << n << " " << v;
    }
  }
}

// Linear data (partition of unity): trilinear sampling of any leaf reproduces it, so the
// runtime's sample equals f_v(x) to float rounding: stored values have |f| <= ~1.2, relative
// rounding 6e-8 per value, 8 corners: <= 1e-6 with margin.
TEST(AdaptiveBakeFile, SamplingReproducesLinearData) {
  for (int levels : {2, 3}) {
    SyntheticAdaptiveSpec spec = spec3();
    spec.levels = levels;
    const Written w = writeAndOpen(spec, "linear" + std::to_string(levels));
    const RemoveOnExit cleanup{w.path};
    const BakeSamples& s = w.file.samples();
    const std::size_t V = w.bake.vertexCount();
    const double a = spec.margin, e = spec.margin + spec.boxCells;
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> box(a - 2.0, e + 2.0), unit(0.0, 1.0);
    std::vector<double> out(V);
    std::vector<int> perLevel(std::size_t(levels), 0);
    for (int n = 0; n < 20000; ++n) {
      double u[3] = {box(rng), box(rng), box(rng)};
      // A quarter of the points on a lattice plane of the coarsest level (interfaces lie there).
      if (n % 4 == 0) u[n % 3] = std::floor(u[n % 3] / 4.0) * 4.0;
      const Vec3 x = world(w.bake, u[0], u[1], u[2]);
      int refLevel = -1;
      std::vector<double> ref(V);
      if (!w.bake.reference(x, ref.data(), &refLevel)) continue;
      const double present = sampleBakeWeights(s, x, out.data());
      ASSERT_NEAR(present, 1.0, 1e-12) << "point " << n;
      double sum = 0.0;
      for (std::size_t v = 0; v < V; ++v) {
        ASSERT_NEAR(out[v], linearAt(w.bake, v, x), 1e-6) << "point " << n << " vertex " << v << " level " << refLevel;
        sum += out[v];
      }
      ASSERT_NEAR(sum, 1.0, 1e-6);
      ++perLevel[std::size_t(refLevel)];
    }
    for (int l = 0; l < levels; ++l) EXPECT_GT(perLevel[std::size_t(l)], 500) << "points sampled at level " << l;
  }
}

// A non-linear conforming field (random free nodes, hanging nodes constrained): the runtime
// rule picks the leaf holding the point (the test's own leaf sets), so it reproduces the
// reference exactly (both interpolate the same floats: 1e-12), and it is continuous across
// interfaces: points 1e-7 voxel either side of a lattice plane differ by at most the field's
// slope (|value| <= 1 per unit cell: 2 per voxel) x 2e-7, where a wrong hanging value or level
// choice would give O(1).
TEST(AdaptiveBakeFile, SamplingIsTheConformingFieldAndContinuous) {
  const SyntheticAdaptiveSpec spec = spec3(true);
  const Written w = writeAndOpen(spec, "random");
  const RemoveOnExit cleanup{w.path};
  const BakeSamples& s = w.file.samples();
  const std::size_t V = w.bake.vertexCount();
  const double a = spec.margin, e = spec.margin + spec.boxCells;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> box(a, e);
  std::vector<double> out(V), ref(V), left(V), right(V);
  int checked = 0, straddling = 0;
  for (int n = 0; n < 20000; ++n) {
    double u[3] = {box(rng), box(rng), box(rng)};
    const Vec3 x = world(w.bake, u[0], u[1], u[2]);
    int level = -1;
    ASSERT_TRUE(w.bake.reference(x, ref.data(), &level));
    ASSERT_EQ(bakeSampleLevel(s, x), level) << "point " << n;
    sampleBakeWeights(s, x, out.data());
    for (std::size_t v = 0; v < V; ++v) ASSERT_NEAR(out[v], ref[v], 1e-12) << "point " << n << " vertex " << v;
    ++checked;
    // Continuity across a plane of the fine lattice through the point's neighbourhood.
    const int axis = n % 3;
    u[axis] = std::round(u[axis]);
    if (u[axis] <= a || u[axis] >= e) continue;
    double lo[3] = {u[0], u[1], u[2]}, hi[3] = {u[0], u[1], u[2]};
    lo[axis] -= 1e-7;
    hi[axis] += 1e-7;
    const Vec3 xl = world(w.bake, lo[0], lo[1], lo[2]), xr = world(w.bake, hi[0], hi[1], hi[2]);
    sampleBakeWeights(s, xl, left.data());
    sampleBakeWeights(s, xr, right.data());
    if (bakeSampleLevel(s, xl) != bakeSampleLevel(s, xr)) ++straddling;
    for (std::size_t v = 0; v < V; ++v) ASSERT_NEAR(left[v], right[v], 1e-6) << "point " << n << " vertex " << v;
  }
  EXPECT_EQ(checked, 20000);
  EXPECT_GT(straddling, 100) << "pairs on two levels (the interfaces were crossed)";
}

// bind at points at least 3 voxels inside (no surface blend): the runtime rule's weights,
// renormalised (sum 1 to rounding already).
TEST(AdaptiveBakeFile, BindsDeepPoints) {
  const SyntheticAdaptiveSpec spec = spec3();
  const Written w = writeAndOpen(spec, "bind");
  const RemoveOnExit cleanup{w.path};
  const std::size_t V = w.bake.vertexCount();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> box(spec.margin + 3.0, spec.margin + spec.boxCells - 3.0);
  std::vector<Vec3> points;
  for (int n = 0; n < 4000; ++n) points.push_back(world(w.bake, box(rng), box(rng), box(rng)));
  HarmonicBindOptions options;
  options.threshold = 0.0;
  HarmonicBindReport report;
  const HarmonicBinding bound = bindHarmonicPoints(w.file, points, options, &report);
  EXPECT_EQ(report.outside, 0u);
  EXPECT_EQ(report.nearSurface, 0u);
  EXPECT_EQ(report.missingCorners, 0u);
  for (std::size_t p = 0; p < points.size(); ++p) {
    std::vector<double> dense(V, 0.0);
    for (auto k = bound.weights.offsets[p]; k < bound.weights.offsets[p + 1]; ++k)
      dense[bound.weights.columns[k]] = bound.weights.values[k];
    for (std::size_t v = 0; v < V; ++v) ASSERT_NEAR(dense[v], linearAt(w.bake, v, points[p]), 2e-6) << p << " " << v;
  }
  // Outside points take the nearest inside sample (a level-0 sample): they bind too.
  const std::vector<Vec3> outside = {world(w.bake, 1.0, 1.0, 1.0)};
  const HarmonicBinding far = bindHarmonicPoints(w.file, outside, options, &report);
  EXPECT_EQ(report.outside, 1u);
  EXPECT_GT(far.weights.nonZeros(), 0u);
}

TEST(AdaptiveBakeFile, VersionOneBakesHaveOneLevel) {
  const testing::TestBake& b = testing::testBake("cube", testing::cubeMesh(), 24);
  EXPECT_EQ(b.file.metadata().formatVersion, 1);
  EXPECT_EQ(b.file.metadata().levels, 1);
  EXPECT_TRUE(b.file.samples().coarseLevels.empty());
  EXPECT_TRUE(b.file.stats().levelSamples.empty());
  const Vec3 centre = 0.5 * (b.cage.boundsMin + b.cage.boundsMax);
  EXPECT_EQ(bakeSampleLevel(b.file.samples(), centre), 0);
}

// Version 1's sampling is untouched: addBakeWeights is detail::addTrilinearWeights, bitwise,
// on a version-1 bake everywhere (also off the valued samples), and on a version-2 bake's
// level-0 cells.
TEST(AdaptiveBakeFile, LevelZeroSamplingIsVersionOnesBitwise) {
  const testing::TestBake& b = testing::testBake("l_prism", testing::lPrismMesh(), 32);
  const Written w = writeAndOpen(spec3(true), "level0");
  const RemoveOnExit cleanup{w.path};
  for (const BakeSamples* s : {&b.file.samples(), &w.file.samples()}) {
    const BakeGridLayout& L = s->layout;
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(-1.5, 1.0);
    const std::size_t V = s->vertexCount;
    std::vector<double> ours(V), theirs(V);
    int compared = 0;
    for (int n = 0; n < 20000; ++n) {
      const Vec3 x = L.origin + L.voxelSize * Vec3{(u(rng) + 1.5) / 2.5 * (L.dims[0] + 1) - 1, (u(rng) + 1.5) / 2.5 * (L.dims[1] + 1) - 1,
                                                   (u(rng) + 1.5) / 2.5 * (L.dims[2] + 1) - 1};
      std::fill(ours.begin(), ours.end(), 0.0);
      std::fill(theirs.begin(), theirs.end(), 0.0);
      int level = -2;
      const double p = addBakeWeights(*s, x, 0.75, ours.data(), &level);
      if (!s->coarseLevels.empty() && level != 0) continue;  // version 2: level-0 cells only
      const double q = detail::addTrilinearWeights(*s, x, 0.75, theirs.data());
      ASSERT_EQ(p, q);
      for (std::size_t v = 0; v < V; ++v) ASSERT_EQ(ours[v], theirs[v]) << "point " << n << " vertex " << v;
      ++compared;
    }
    EXPECT_GT(compared, 1000);
  }
}

TEST(AdaptiveBakeFile, OpensInVdbPrint) {
  const char* tool = "/usr/bin/vdb_print";
  if (::access(tool, X_OK) != 0) GTEST_SKIP() << tool << " is not installed (Debian: libopenvdb-tools): not tested";
  SyntheticAdaptiveSpec spec = spec3();
  const SyntheticAdaptiveBake b = testing::makeSyntheticAdaptiveBake(spec);
  const std::string path = tempPath("print.vdb"), listing = tempPath("print.txt");
  b.write(path);
  const int rc = std::system((std::string(tool) + " -l '" + path + "' > '" + listing + "' 2>&1").c_str());
  EXPECT_EQ(rc, 0);
  std::ifstream in(listing);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* name : {"w.0_level_0", "w.7_level_2", "leaves_level_1", "cage.sdf"})
    EXPECT_NE(text.find(name), std::string::npos) << name << " not listed:\n" << text.substr(0, 2000);
  std::remove(path.c_str());
  std::remove(listing.c_str());
}

// Damaged version-2 files: every one is Error(DataError) naming the file, one line.
class DamagedAdaptiveBake : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SyntheticAdaptiveSpec spec;
    spec.boxCells = 24;
    bake_ = new SyntheticAdaptiveBake(testing::makeSyntheticAdaptiveBake(spec));
  }
  static void TearDownTestSuite() { delete bake_; }

  // Writes the grids (after `edit`) with `meta` and expects open() to refuse them.
  template <class Edit>
  void expectRefused(const std::string& name, BakeMetadata meta, Edit edit, const std::string& expected) {
    openvdb::GridPtrVec grids = makeAdaptiveBakeGrids(name, meta.layout, meta.cageVertices.size(), bake_->levels, 1e-9);
    auto sdf = bake_->signedDistance();
    sdf->setName(kSignedDistanceGridName);
    setGridChecksum(*sdf);
    grids.push_back(sdf);
    meta.formatVersion = kBakeFormatVersionAdaptive;
    meta.levels = int(bake_->levels.size());
    for (const auto& level : bake_->levels) {
      meta.levelSamples.push_back(std::int64_t(level.nodes.size()));
      meta.levelLeaves.push_back(std::int64_t(level.leaves.size()));
    }
    edit(meta, grids);
    const std::string path = tempPath(name + ".vdb");
    writeBakeFile(path, meta, grids);
    try {
      HarmonicBakeFile::open(path);
      ADD_FAILURE() << name << ": opened";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataError) << name;
      EXPECT_EQ(e.file(), path) << name;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << name << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << name << ": " << e.what();
    }
    std::remove(path.c_str());
  }
  static openvdb::GridBase::Ptr grid(openvdb::GridPtrVec& grids, const std::string& name) {
    for (auto& g : grids)
      if (g->getName() == name) return g;
    return nullptr;
  }
  static SyntheticAdaptiveBake* bake_;
};
SyntheticAdaptiveBake* DamagedAdaptiveBake::bake_ = nullptr;

TEST_F(DamagedAdaptiveBake, IntactFileOpens) {
  const std::string path = tempPath("intact.vdb");
  bake_->write(path);
  EXPECT_EQ(HarmonicBakeFile::open(path).metadata().levels, 3);
  const BakeFileSummary summary = describeBakeFile(path);
  EXPECT_EQ(summary.missingWeightGrids, 0u);
  EXPECT_TRUE(summary.hasSignedDistance);
  std::remove(path.c_str());
}

TEST_F(DamagedAdaptiveBake, WrongLevelMetadata) {
  expectRefused("samples", bake_->meta, [](BakeMetadata& m, openvdb::GridPtrVec&) { m.levelSamples[1] += 1; },
                "cagebake.level_1_samples");
  expectRefused("leaves", bake_->meta, [](BakeMetadata& m, openvdb::GridPtrVec&) { m.levelLeaves[2] -= 1; },
                "cagebake.level_2_leaves");
  expectRefused("levels", bake_->meta,
                [](BakeMetadata& m, openvdb::GridPtrVec&) {
                  m.levels = 4;
                  m.levelSamples.push_back(1);
                  m.levelLeaves.push_back(1);
                },
                "has no grid 'leaves_level_3'");
  expectRefused("level_count", bake_->meta, [](BakeMetadata& m, openvdb::GridPtrVec&) {
    m.levels = 17;
    m.levelSamples.resize(17, 0);
    m.levelLeaves.resize(17, 0);
  }, "cagebake.levels' is 17");
  expectRefused("tag", bake_->meta,
                [](BakeMetadata&, openvdb::GridPtrVec& g) { grid(g, "w.2_level_1")->insertMeta("cagebake.level", openvdb::Int64Metadata(2)); },
                "not tagged as level 1");
}

TEST_F(DamagedAdaptiveBake, MissingLevelGrid) {
  expectRefused("missing", bake_->meta,
                [](BakeMetadata&, openvdb::GridPtrVec& g) { g.erase(std::find(g.begin(), g.end(), grid(g, "w.3_level_1"))); },
                "has no grid 'w.3_level_1'");
  expectRefused("missing_mask", bake_->meta,
                [](BakeMetadata&, openvdb::GridPtrVec& g) { g.erase(std::find(g.begin(), g.end(), grid(g, "leaves_level_2"))); },
                "has no grid 'leaves_level_2'");
}

TEST_F(DamagedAdaptiveBake, ChecksumMismatch) {
  expectRefused("checksum", bake_->meta,
                [](BakeMetadata&, openvdb::GridPtrVec& g) {
                  auto w = openvdb::gridPtrCast<openvdb::FloatGrid>(grid(g, "w.2_level_2"));
                  const auto it = w->tree().cbeginValueOn();
                  w->tree().setValue(it.getCoord(), *it + 0.25f);
                },
                "grid w.2_level_2 fails its checksum");
  expectRefused("mask_checksum", bake_->meta,
                [](BakeMetadata&, openvdb::GridPtrVec& g) {
                  openvdb::gridPtrCast<openvdb::MaskGrid>(grid(g, "leaves_level_1"))->tree().setValueOff(
                      openvdb::gridPtrCast<openvdb::MaskGrid>(grid(g, "leaves_level_1"))->tree().cbeginValueOn().getCoord());
                },
                "grid leaves_level_1 fails its checksum");
}

TEST_F(DamagedAdaptiveBake, InconsistentLevels) {
  expectRefused("corner", bake_->meta,
                [](BakeMetadata& m, openvdb::GridPtrVec& g) {
                  auto mask = openvdb::gridPtrCast<openvdb::MaskGrid>(grid(g, "leaves_level_2"));
                  mask->tree().setValueOn(openvdb::Coord(0, 0, 0));  // a leaf cell with no stored corner
                  setGridChecksum(*mask);
                  m.levelLeaves[2] += 1;
                },
                "level 2 leaf cell (0, 0, 0) has a corner without weights");
  expectRefused("transform", bake_->meta,
                [](BakeMetadata& m, openvdb::GridPtrVec& g) { grid(g, "w.1_level_1")->setTransform(levelTransform(m.layout, 2)); },
                "another transform than level 1");
}

}  // namespace
}  // namespace cagebake
