// Opening a harmonic bake (runtime/harmonic_bake_file.h): the flat table holds exactly what the
// file stores, inside/outside flags agree with the baker, damaged files are refused, the
// nearest inside sample is the nearest.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "cagebake/grids/error.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::TestBake;
using testing::testBake;

TEST(RuntimeBakeFile, MetadataIsTheRestCage) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  const BakeMetadata& m = b.file.metadata();
  EXPECT_EQ(m.cageVertices, b.cage.vertices);
  EXPECT_EQ(m.cageTriangles, b.cage.triangles);
  EXPECT_EQ(m.cageFingerprint, cageFingerprint(b.cage));
  EXPECT_EQ(b.file.vertexCount(), b.cage.vertexCount());
  EXPECT_EQ(b.file.stats().weightGrids, b.cage.vertexCount());
  EXPECT_EQ(b.file.stats().otherGrids, 0u);
}

TEST(RuntimeBakeFile, TableHoldsExactlyTheStoredValues) {
  for (const auto& [name, mesh, resolution] :
       {std::tuple{"cube", testing::cubeMesh(), 24}, std::tuple{"l_prism", testing::lPrismMesh(), 32}}) {
    const TestBake& b = testBake(name, mesh, resolution);
    const BakeSamples& s = b.file.samples();
    const std::size_t V = b.cage.vertexCount(), N = b.valued.size();
    ASSERT_EQ(s.rows(), N) << name << ": one row per valued sample";
    const auto& dims = s.layout.dims;
    std::size_t inside = 0;
    for (std::size_t n = 0; n < N; ++n) {
      const std::int64_t f = b.valued[n];
      const int i = int(f % dims[0]), j = int((f / dims[0]) % dims[1]), k = int(f / (std::int64_t(dims[0]) * dims[1]));
      const std::int64_t row = s.rowAt(i, j, k);
      ASSERT_GE(row, 0) << name << " sample " << f;
      EXPECT_EQ(s.rowSample[std::size_t(row)], f);
      EXPECT_EQ(bool(s.rowInside[std::size_t(row)]), !b.band[n]) << name << " sample " << f;
      EXPECT_EQ(s.sdfAt(i, j, k) < 0.0f, !b.band[n]);
      inside += !b.band[n];
      double sum = 0.0;
      for (std::size_t v = 0; v < V; ++v) {
        ASSERT_EQ(s.weights(row)[v], testing::storedWeight(b, v, i, j, k)) << name << " sample " << f << " vertex " << v;
        sum += s.weights(row)[v];
      }
      EXPECT_NEAR(sum, 1.0, 1e-5) << name << " sample " << f;
    }
    EXPECT_EQ(b.file.stats().insideSamples, inside);
    EXPECT_LE(b.file.stats().maxSampleUnityError, 1e-5) << name;
    // Samples without a row have no weights in any grid.
    std::mt19937 rng(5);
    for (int t = 0; t < 2000; ++t) {
      const int i = int(rng() % unsigned(dims[0])), j = int(rng() % unsigned(dims[1])), k = int(rng() % unsigned(dims[2]));
      if (s.rowAt(i, j, k) >= 0) continue;
      for (std::size_t v = 0; v < V; ++v) ASSERT_EQ(testing::storedWeight(b, v, i, j, k), 0.0f);
      EXPECT_GE(s.sdfAt(i, j, k), 0.0f);
    }
  }
}

TEST(RuntimeBakeFile, TrilinearSignedDistanceMatchesOpenVdb) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 2.3);
  const double h = b.file.layout().voxelSize;
  for (int t = 0; t < 5000; ++t) {
    const Vec3 x{u(rng), u(rng), 0.4 * u(rng)};
    // OpenVDB interpolates in float; we interpolate the same floats in double.
    EXPECT_NEAR(bakeSignedDistance(b.file.samples(), x), testing::vdbSignedDistance(b, x), 1e-5 * h) << t;
  }
}

TEST(RuntimeBakeFile, NearestInsideSampleIsTheNearest) {
  const TestBake& b = testBake("l_prism", testing::lPrismMesh(), 32);
  const BakeSamples& s = b.file.samples();
  std::vector<std::int64_t> insideRows;
  for (std::size_t r = 0; r < s.rows(); ++r)
    if (s.rowInside[r]) insideRows.push_back(std::int64_t(r));
  std::mt19937_64 rng(11);
  const auto& d = s.layout.dims;
  std::uniform_real_distribution<double> ux(-20, d[0] + 20), uy(-20, d[1] + 20), uz(-20, d[2] + 20), near(-0.6, 0.6);
  for (int t = 0; t < 3000; ++t) {
    Vec3 u{ux(rng), uy(rng), uz(rng)};
    if (t % 3 == 0) u = Vec3{std::round(u.x), std::round(u.y), std::round(u.z)} + Vec3{near(rng), near(rng), 0.5};  // ties
    double best = HUGE_VAL;
    std::int64_t bestSample = -1;
    for (std::int64_t r : insideRows) {
      const auto c = s.coordinates(r);
      const double dd = squaredNorm(u - Vec3{double(c[0]), double(c[1]), double(c[2])});
      const std::int64_t f = s.rowSample[std::size_t(r)];
      if (dd < best || (dd == best && f < bestSample)) {
        best = dd;
        bestSample = f;
      }
    }
    const std::int64_t row = s.nearestInsideRow(u);
    ASSERT_GE(row, 0);
    EXPECT_EQ(s.rowSample[std::size_t(row)], bestSample) << "query " << u.x << " " << u.y << " " << u.z;
  }
}

void writeText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

using testing::openError;

TEST(RuntimeBakeFile, RefusesMissingAndForeignFiles) {
  std::string message;
  EXPECT_EQ(openError(testing::testTempDir() + "/missing.vdb", &message), ExitCode::NoInput);
  const std::string text = testing::testTempDir() + "/text.vdb";
  writeText(text, "not a bake\n");
  EXPECT_EQ(openError(text, &message), ExitCode::DataError);
  EXPECT_NE(message.find("not an OpenVDB file"), std::string::npos) << message;
  const std::string empty = testing::testTempDir() + "/empty.vdb";
  writeText(empty, "");
  EXPECT_EQ(openError(empty, &message), ExitCode::DataError);
  EXPECT_FALSE(hasOpenVdbMagic(text));
}

TEST(RuntimeBakeFile, RefusesTruncatedBake) {
  const TestBake& b = testBake("cube", testing::cubeMesh(), 24);
  std::ifstream in(b.path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(hasOpenVdbMagic(b.path));
  for (double fraction : {0.1, 0.5, 0.9}) {
    const std::string cut = testing::testTempDir() + "/cut.vdb";
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(double(bytes.size()) * fraction));
    std::string message;
    EXPECT_EQ(openError(cut, &message), ExitCode::DataError) << fraction;
  }
}

TEST(RuntimeBakeFile, RefusesDamagedBakes) {
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  const struct {
    testing::BakeDamage damage;
    const char* phrase;
  } cases[] = {{testing::BakeDamage::NoMetadata, "not a cagebake bake"},
               {testing::BakeDamage::MissingWeightGrid, "has no grid 'w.3'"},
               {testing::BakeDamage::DoubleWeightGrid, "'w.2' is not a float grid"},
               {testing::BakeDamage::ShiftedTransform, "'w.1' has another transform"},
               {testing::BakeDamage::InsideWithoutWeights, "inside the cage (cage.sdf < 0) but has no weights"},
               {testing::BakeDamage::FlippedValue, "grid w.4 fails its checksum"}};
  for (const auto& c : cases) {
    const std::string path = testing::writeDamagedBake(cage, 12, testing::testTempDir() + "/damaged.vdb", c.damage);
    std::string message;
    EXPECT_EQ(openError(path, &message), ExitCode::DataError) << c.phrase;
    EXPECT_NE(message.find(c.phrase), std::string::npos) << message;
  }
  // A grid the bake does not name is ignored (counted).
  const std::string extra =
      testing::writeDamagedBake(cage, 12, testing::testTempDir() + "/extra.vdb", testing::BakeDamage::ExtraGrid);
  EXPECT_EQ(HarmonicBakeFile::open(extra).stats().otherGrids, 1u);
}

}  // namespace
}  // namespace cagebake
