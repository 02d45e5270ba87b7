// The table section of a bake (docs/formats.md "Table section"; runtime/src/bake_table.cpp):
// opening from it gives exactly the table the grids give (every array, bitwise) and the same
// binds; a damaged, truncated, extended or inconsistent section is refused (exit 65), a file
// without one is read from its grids.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "cagebake/bake/bake_writer.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/bake_samples_compare.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/verify/bake_grid_table.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// What `verify` compares the section with (BakeGridTable::gridSamples).
std::shared_ptr<const BakeSamples> gridSamplesOf(const std::string& path) {
  BakeGridLoadOptions options;
  options.gridSamples = true;
  return loadBakeGrids(path, options).gridSamples;
}

HarmonicBakeFile openFromGrids(const std::string& path) {
  HarmonicBakeFile::OpenOptions options;
  options.ignoreTable = true;
  return HarmonicBakeFile::open(path, options);
}

void expectSameSamples(const BakeSamples& a, const BakeSamples& b, const std::string& name) {
  EXPECT_EQ(a.layout.dims, b.layout.dims) << name;
  EXPECT_EQ(a.vertexCount, b.vertexCount) << name;
  EXPECT_EQ(a.blockDims, b.blockDims) << name;
  EXPECT_EQ(a.blockSlot, b.blockSlot) << name;
  EXPECT_EQ(a.slotRow, b.slotRow) << name;
  EXPECT_EQ(a.slotSdf, b.slotSdf) << name;
  EXPECT_EQ(a.outsideSdf, b.outsideSdf) << name;
  EXPECT_EQ(a.slotCellCut, b.slotCellCut) << name;
  EXPECT_EQ(a.rowSample, b.rowSample) << name;
  EXPECT_EQ(a.rowInside, b.rowInside) << name;
  EXPECT_EQ(a.boundaryRows, b.boundaryRows) << name;
  EXPECT_EQ(a.boundaryCoords, b.boundaryCoords) << name;
  EXPECT_EQ(a.boundaryAxis, b.boundaryAxis) << name;
  ASSERT_EQ(a.rows(), b.rows()) << name;
  EXPECT_EQ(std::memcmp(a.weights(0), b.weights(0), a.rows() * a.vertexCount * sizeof(float)), 0) << name << ": weights";
}

TEST(RuntimeBakeTable, GivesExactlyTheGridsTable) {
  for (const auto& [name, mesh, resolution] :
       {std::tuple{"cube", testing::cubeMesh(), 24}, std::tuple{"l_prism", testing::lPrismMesh(), 32}}) {
    const testing::TestBake& b = testing::testBake(name, mesh, resolution);
    const HarmonicBakeFile table = HarmonicBakeFile::open(b.path), grids = openFromGrids(b.path);
    EXPECT_EQ(table.metadata().tableVersion, kBakeTableVersion) << name;
    EXPECT_TRUE(table.stats().table) << name;
    EXPECT_TRUE(table.samples().rowWeightsMapped) << name;
    EXPECT_FALSE(grids.stats().table) << name;
    expectSameSamples(table.samples(), grids.samples(), name);
    const BakeFileStats &s = table.stats(), &g = grids.stats();
    EXPECT_EQ(s.weightGrids, g.weightGrids);
    EXPECT_EQ(s.weightVoxels, g.weightVoxels);
    EXPECT_EQ(s.valuedSamples, g.valuedSamples);
    EXPECT_EQ(s.insideSamples, g.insideSamples);
    EXPECT_EQ(s.boundarySamples, g.boundarySamples);
    EXPECT_EQ(s.cutCells, g.cutCells);
    EXPECT_EQ(s.maxSampleUnityError, g.maxSampleUnityError);

    // Binds read only the table: the same rows, bitwise, inside, near and outside the cage.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.4, 1.4);
    std::vector<Vec3> points(3000);
    for (Vec3& p : points) p = {u(rng), u(rng), u(rng)};
    const HarmonicBinding x = bindHarmonicPoints(table, points, HarmonicBindOptions{});
    const HarmonicBinding y = bindHarmonicPoints(grids, points, HarmonicBindOptions{});
    EXPECT_EQ(x.weights.offsets, y.weights.offsets) << name;
    EXPECT_EQ(x.weights.columns, y.weights.columns) << name;
    EXPECT_EQ(x.weights.values, y.weights.values) << name;
    EXPECT_EQ(x.flags, y.flags) << name;
  }
}

TEST(RuntimeBakeTable, CopiesKeepTheMappingAlive) {
  const testing::TestBake& b = testing::testBake("cube", testing::cubeMesh(), 24);
  BakeSamples copy;
  {
    const HarmonicBakeFile table = HarmonicBakeFile::open(b.path);
    copy = table.samples();
  }
  const HarmonicBakeFile grids = openFromGrids(b.path);
  expectSameSamples(copy, grids.samples(), "copy");
}

TEST(RuntimeBakeTable, WithoutTheSectionReadsTheGrids) {
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  BakeWriteOptions options;
  options.bake.resolution = 16;
  options.toolVersion = "test";
  const std::string with = testing::testTempDir() + "/with_table.vdb", without = testing::testTempDir() + "/no_table.vdb";
  writeHarmonicBake(cage, "cube", with, options);
  options.writeTable = false;
  writeHarmonicBake(cage, "cube", without, options);
  const HarmonicBakeFile a = HarmonicBakeFile::open(with), b = HarmonicBakeFile::open(without);
  EXPECT_TRUE(a.stats().table);
  EXPECT_FALSE(b.stats().table);
  EXPECT_EQ(b.metadata().tableVersion, 0);
  expectSameSamples(a.samples(), b.samples(), "without");
  EXPECT_FALSE(gridSamplesOf(without));  // verify has no section to compare there
  // The section comes after the grids: the file without it is the file with it, up to there
  // (but for the metadata flag and the UUID, which hashes the rest of the file).
  EXPECT_LT(readBytes(without).size(), readBytes(with).size());
}

using testing::openError;

template <class T>
T at(const std::string& bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof v);
  return v;
}
template <class T>
void put(std::string& bytes, std::size_t offset, T v) {
  std::memcpy(bytes.data() + offset, &v, sizeof v);
}

// Recomputes every CRC of the section (as a writer would have): the defects below then reach
// the consistency checks behind the checksums.
void resealSection(std::string& bytes) {
  const std::size_t footer = bytes.size() - 32;
  const std::size_t start = std::size_t(at<std::uint64_t>(bytes, footer + 8));
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data()) + start;
  const std::uint64_t V = at<std::uint64_t>(bytes, start + 16), rows = at<std::uint64_t>(bytes, start + 24),
                      slots = at<std::uint64_t>(bytes, start + 32);
  const auto align = [](std::uint64_t x, std::uint64_t a) { return (x + a - 1) / a * a; };
  const std::uint64_t rowSample = align(4096 + rows * V * 4, 64);
  const std::uint64_t crcs = align(rowSample + rows * 8 + slots * 8 + slots * 2048, 8);
  const std::uint64_t chunks = (crcs + (1u << 20) - 1) >> 20;
  for (std::uint64_t c = 0; c < chunks; ++c) {
    const std::uint64_t from = c << 20, to = std::min(crcs, from + (1u << 20));
    put<std::uint32_t>(bytes, std::size_t(start + crcs + 4 * c), std::uint32_t(crc32_z(0, p + from, std::size_t(to - from))));
  }
  const std::size_t tail = footer - (start + std::size_t(crcs)) + 24;
  put<std::uint32_t>(bytes, footer + 24, std::uint32_t(crc32_z(0, p + crcs, tail)));
}

TEST(RuntimeBakeTable, RefusesDamagedSections) {
  const testing::TestBake& b = testing::testBake("cube", testing::cubeMesh(), 24);
  const std::string good = readBytes(b.path);
  const std::size_t footer = good.size() - 32;
  const std::size_t start = std::size_t(at<std::uint64_t>(good, footer + 8));
  const std::uint64_t rows = at<std::uint64_t>(good, start + 24), V = at<std::uint64_t>(good, start + 16);
  const std::size_t rowSample = (std::size_t(4096 + rows * V * 4) + 63) / 64 * 64;
  ASSERT_EQ(start % 4096, 0u);
  ASSERT_GT(rows, 2u);
  const std::string path = testing::testTempDir() + "/damaged_table.vdb";
  const auto expectRefused = [&](const std::string& bytes, const std::string& phrase) {
    writeBytes(path, bytes);
    std::string message;
    EXPECT_EQ(openError(path, &message), ExitCode::DataError) << phrase;
    EXPECT_NE(message.find(phrase), std::string::npos) << message;
  };
  std::string bytes = good;
  bytes[start + 4096 + 4 * (V + 1) + 2] ^= 0x10;  // a weight of row 1
  expectRefused(bytes, "table section fails its checksum (damaged file, near byte");
  bytes = good;
  bytes[footer - 3] ^= 0x01;  // the CRC table (or the padding before the footer)
  expectRefused(bytes, "table section fails its checksum");
  bytes = good;
  put<std::uint64_t>(bytes, footer + 8, start + 4096);
  expectRefused(bytes, "table section has a damaged footer");
  expectRefused(good.substr(0, good.size() - 1), "table section is missing or damaged at the end of the file");
  expectRefused(good + std::string(1, '\0'), "table section is missing or damaged at the end of the file");
  // Well sealed but inconsistent: rows out of order, a sample off the layout, another vertex count.
  bytes = good;
  const std::int64_t r0 = at<std::int64_t>(bytes, start + rowSample), r1 = at<std::int64_t>(bytes, start + rowSample + 8);
  put<std::int64_t>(bytes, start + rowSample, r1);
  put<std::int64_t>(bytes, start + rowSample + 8, r0);
  resealSection(bytes);
  expectRefused(bytes, "table section has its rows out of order (row 1)");
  bytes = good;
  put<std::int64_t>(bytes, start + rowSample, -1);
  resealSection(bytes);
  expectRefused(bytes, "table section has a sample off the layout (row 0)");
  bytes = good;
  put<std::uint64_t>(bytes, start + 16, V + 1);
  expectRefused(bytes, "weights per sample, the cage has");
  // The file's grids are untouched by all of these: read from them, every one opens.
  writeBytes(path, bytes);
  EXPECT_EQ(openFromGrids(path).samples().rows(), rows);
}

// A section sealed with fresh checksums but holding another weight opens (the checksums and the
// structure hold) and binds from it: only the comparison with the grids, which verify makes
// (cli/verify_bake_command.cpp, check table_section), finds it.
TEST(RuntimeBakeTable, ComparisonWithTheGridsFindsAResealedWeight) {
  const testing::TestBake& b = testing::testBake("cube", testing::cubeMesh(), 24);
  EXPECT_TRUE(compareBakeSamples(HarmonicBakeFile::open(b.path).samples(), openFromGrids(b.path).samples()).same());
  std::string bytes = readBytes(b.path);
  const std::size_t footer = bytes.size() - 32;
  const std::size_t start = std::size_t(at<std::uint64_t>(bytes, footer + 8));
  const std::uint64_t V = at<std::uint64_t>(bytes, start + 16);
  const std::size_t weight = start + 4096 + 4 * std::size_t(V + 1);  // row 1, cage vertex 1
  put<float>(bytes, weight, -at<float>(bytes, weight) - 0.25f);
  resealSection(bytes);
  const std::string path = testing::testTempDir() + "/resealed_table.vdb";
  writeBytes(path, bytes);
  const BakeSamplesDifference d = compareBakeSamples(HarmonicBakeFile::open(path).samples(), openFromGrids(path).samples());
  EXPECT_FALSE(d.same());
  EXPECT_EQ(d.differingWeights, 1u);
  EXPECT_EQ(d.differingOther, 0u);
  EXPECT_NE(d.first.find("1 stored weights differ, the first at sample"), std::string::npos) << d.first;
  // verify's own path to the grids' table (built from its decoded rows) finds it the same way.
  const BakeSamplesDifference v = compareBakeSamples(HarmonicBakeFile::open(path).samples(), *gridSamplesOf(path));
  EXPECT_EQ(v.differingWeights, 1u);
  EXPECT_EQ(v.differingOther, 0u);
  EXPECT_EQ(v.first, d.first);
}

// verify decodes the weights once (BakeGridTable) and builds the grids' table from those rows
// (bakeSamplesOfRows): every array bitwise the one the runtime's own grid reader builds.
TEST(RuntimeBakeTable, VerifysRowsGiveExactlyTheGridsTable) {
  for (const auto& [name, mesh, resolution] :
       {std::tuple{"cube", testing::cubeMesh(), 24}, std::tuple{"l_prism", testing::lPrismMesh(), 32}}) {
    const testing::TestBake& b = testing::testBake(name, mesh, resolution);
    const std::shared_ptr<const BakeSamples> rows = gridSamplesOf(b.path);
    ASSERT_TRUE(rows) << name;
    expectSameSamples(*rows, openFromGrids(b.path).samples(), name);
  }
  // Not asked for, or no table section: none built.
  const testing::TestBake& b = testing::testBake("cube", testing::cubeMesh(), 24);
  EXPECT_FALSE(loadBakeGrids(b.path).gridSamples);
}

}  // namespace
}  // namespace cagebake
