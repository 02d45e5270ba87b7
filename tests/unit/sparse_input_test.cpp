// The adaptive bake's sparse input (bake/src/sparse_voxelizer.h, sample_blocks.h, band_planner.h
// planValuedSamplesSparse; docs/harmonic.md "Sparse adaptive input"): wherever the dense
// voxeliser, layout, composite system and band planner also run, the sparse ones must give the
// same classes, cuts, walls, layout, matrix and (restricted to what recipes read) band, bitwise.
#include <gtest/gtest.h>

#include "adaptive_layout.h"
#include "band_planner.h"
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/surface_cells.h"
#include "composite_system.h"
#include "sparse_checks.h"
#include "sparse_voxelizer.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using harmonic::SampleClass;

using testing::sameBits;

struct Case {
  std::string name;
  Cage cage;
  int resolution;
};

// Every test cage (convex, L/U prisms, a comb with a 0.004 tooth, blobs) and a rotated, off-lattice
// cube, at resolutions where blocks are partly outside the grid (dims not multiples of 8).
std::vector<Case> cases() {
  std::vector<Case> out;
  for (const auto& c : testing::allCages()) out.push_back({c.name, c.cage, 29});
  out.push_back({"rotated cube", makeCage(testing::transformed(testing::cubeMesh(), 1.3, Vec3(0.3, 0.7, 0.2), Vec3(0.1, 0.2, 0.3)), "c"), 37});
  out.push_back({"U prism", makeCage(testing::uPrismMesh(), "u"), 64});
  out.push_back({"comb", makeCage(testing::thinCombMesh(), "comb"), 48});
  return out;
}

TEST(SparseVoxelizer, AgreesWithTheDenseVoxeliserBitwise) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name + " at " + std::to_string(c.resolution));
    const BakeDomain d = makeBakeDomain(c.cage, c.resolution);
    const CageVoxelization dense = voxelizeCage(c.cage, d);
    const SparseCageVoxelization sparse = voxelizeCageSparse(c.cage, d);
    ASSERT_EQ(dense.repairedSegments, 0);
    EXPECT_EQ(sparse.insideSamples, dense.insideSamples);
    EXPECT_EQ(testing::classMismatches(sparse.classes, dense.system.classes, d), 0);
    if (c.resolution >= 48) EXPECT_LT(sparse.classes.surfaceBlocks(), sparse.classes.blockCount());  // not every block stored
    ASSERT_EQ(sparse.cuts.size(), dense.system.cuts.size());
    for (std::size_t n = 0; n < sparse.cuts.size(); ++n) {
      const auto& a = sparse.cuts[n];
      const auto& b = dense.system.cuts[n];
      ASSERT_TRUE(a.sample == b.sample && a.direction == b.direction && sameBits(a.theta, b.theta) && a.valueRow == b.valueRow)
          << "cut " << n;
    }
    EXPECT_EQ(sparse.boundaryValues.value, dense.boundaryValues.value);
    EXPECT_EQ(sparse.boundaryValues.column, dense.boundaryValues.column);
    const auto wd = wallCuts(dense, c.cage), ws = wallCuts(sparse, c.cage);
    ASSERT_EQ(ws.size(), wd.size());
    for (std::size_t n = 0; n < ws.size(); ++n)
      ASSERT_TRUE(ws[n].sample == wd[n].sample && sameBits(ws[n].theta1, wd[n].theta1) && sameBits(ws[n].theta2, wd[n].theta2) &&
                  ws[n].row1 == wd[n].row1 && ws[n].row2 == wd[n].row2 && ws[n].opposite == wd[n].opposite);
    // Counting each class over the blocks matches the dense count.
    const std::int64_t outside = std::count(dense.system.classes.begin(), dense.system.classes.end(), SampleClass::Outside);
    EXPECT_EQ(sparse.classes.count(SampleClass::Outside), outside);
  }
}

TEST(SparseVoxelizer, LayoutSystemAndBandMatchTheDensePath) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name + " at " + std::to_string(c.resolution));
    const BakeDomain d = makeBakeDomain(c.cage, c.resolution);
    const CageVoxelization dense = voxelizeCage(c.cage, d);
    const SparseCageVoxelization sparse = voxelizeCageSparse(c.cage, d);
    harmonic::AdaptiveLayoutOptions o;
    o.maxLevels = 4;
    o.bandWidth = 2;
    const auto ld = harmonic::buildAdaptiveLayout(dense.system, o);
    const auto ls = harmonic::buildAdaptiveLayout(sparse.input(), o);
    EXPECT_EQ(ls.boundaryCells, ld.boundaryCells);
    for (int l = 0; l < o.maxLevels; ++l) EXPECT_EQ(ls.leaves[std::size_t(l)].keys, ld.leaves[std::size_t(l)].keys) << "level " << l;
    const auto sd = harmonic::buildCompositeSystem(dense.system, ld);
    const auto ss = harmonic::buildCompositeSystem(sparse.input(), ls);
    EXPECT_EQ(ss.unknownCount, sd.unknownCount);
    EXPECT_EQ(ss.matrix.column, sd.matrix.column);
    EXPECT_EQ(ss.matrix.value, sd.matrix.value);
    EXPECT_EQ(ss.termRow, sd.termRow);
    EXPECT_EQ(ss.termWeight, sd.termWeight);
    EXPECT_EQ(ss.promotedSamples, sd.promotedSamples);

    // Band: the uniform bake's full plan and the sparse plan, each restricted to what its recipes
    // read, are the same arrays.
    const harmonic::LaplaceSystem uniform = harmonic::buildLaplaceSystem(dense.system);
    const auto clippedDense = surfaceCellCorners(c.cage, d);
    const auto clippedSparse = surfaceCellCornerSamples(c.cage, d);
    std::int64_t marked = 0;
    for (std::uint8_t m : clippedDense) marked += m;
    EXPECT_EQ(std::int64_t(clippedSparse.size()), marked);
    const auto wd = wallCuts(dense, c.cage), ws = wallCuts(sparse, c.cage);
    const auto full = harmonic::planValuedSamples(uniform, dense.system.cuts, 2, &clippedDense, &wd);
    const auto near = harmonic::planValuedSamplesSparse(sparse.classes, ss.dirichlet, sparse.cuts, 2, clippedSparse, &ws);
    EXPECT_LT(near.size(), full.size() + 1);
    const auto a = harmonic::compactBand(full), b = harmonic::compactBand(near);
    EXPECT_EQ(b.samples, a.samples);
    EXPECT_EQ(b.kind, a.kind);
    EXPECT_EQ(b.source, a.source);
    EXPECT_EQ(b.bandSamples, a.bandSamples);
    EXPECT_EQ(b.unresolvedBand, a.unresolvedBand);
    EXPECT_EQ(b.averagedBand, a.averagedBand);
    EXPECT_EQ(b.passes, a.passes);
    ASSERT_EQ(b.recipes.size(), a.recipes.size());
    for (std::size_t r = 0; r < a.recipes.size(); ++r)
      ASSERT_TRUE(a.recipes[r].target == b.recipes[r].target && a.recipes[r].kind == b.recipes[r].kind &&
                  a.recipes[r].termBegin == b.recipes[r].termBegin && a.recipes[r].termEnd == b.recipes[r].termEnd);
    ASSERT_EQ(b.ghostTerms.size(), a.ghostTerms.size());
    for (std::size_t t = 0; t < a.ghostTerms.size(); ++t)
      ASSERT_TRUE(a.ghostTerms[t].inside == b.ghostTerms[t].inside && sameBits(a.ghostTerms[t].theta, b.ghostTerms[t].theta) &&
                  a.ghostTerms[t].row == b.ghostTerms[t].row);
    ASSERT_EQ(b.lineTerms.size(), a.lineTerms.size());
    for (std::size_t t = 0; t < a.lineTerms.size(); ++t)
      ASSERT_TRUE(a.lineTerms[t].near == b.lineTerms[t].near && a.lineTerms[t].far == b.lineTerms[t].far &&
                  a.lineTerms[t].steps == b.lineTerms[t].steps);
    ASSERT_EQ(b.planeTerms.size(), a.planeTerms.size());
    for (std::size_t t = 0; t < a.planeTerms.size(); ++t)
      ASSERT_TRUE(a.planeTerms[t].a == b.planeTerms[t].a && a.planeTerms[t].b == b.planeTerms[t].b && a.planeTerms[t].c == b.planeTerms[t].c);
    ASSERT_EQ(b.wallTerms.size(), a.wallTerms.size());
  }
}

TEST(SparseVoxelizer, StoresFewBlocksOnALargeGridAndRejectsBadReach) {
  const Cage cage = makeCage(testing::icosphereMesh(2), "sphere");
  std::vector<double> stored;
  for (int n : {128, 256}) {
    const BakeDomain d = makeBakeDomain(cage, n);
    const SparseCageVoxelization sparse = voxelizeCageSparse(cage, d);
    const double fraction = double(sparse.classes.surfaceBlocks()) / double(sparse.classes.blockCount());
    std::printf("icosphere at %d: %lld of %lld blocks stored (%.1f%%), %.1f MB of classes (dense: %.1f MB)\n", n,
                (long long)sparse.classes.surfaceBlocks(), (long long)sparse.classes.blockCount(), 100 * fraction,
                sparse.classes.bytes() / 1e6, d.sampleCount() / 1e6);
    stored.push_back(double(sparse.classes.surfaceBlocks()));
    if (n == 256) EXPECT_LT(double(sparse.classes.bytes()), 0.3 * double(d.sampleCount()));
  }
  // Surface blocks grow like the surface (x4 per doubling, plus the reach's slab thinning in
  // blocks), never like the volume (x8).
  EXPECT_LT(stored[1] / stored[0], 4.5);
  EXPECT_THROW(voxelizeCageSparse(cage, makeBakeDomain(cage, 16), 1e-3, 0), std::invalid_argument);
}

}  // namespace
}  // namespace cagebake
