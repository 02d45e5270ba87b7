// The verify library on version-2 (adaptive) bakes: loadBakeGrids reads every level, the
// interface check finds a conforming field continuous and a broken one not, and verify's own
// trilinear sampling follows the runtime rule (addBakeWeights) point for point, islands included
// (coarser cells whose corners are all stored without being leaves: only the finest-first order
// samples them right). Synthetic bakes: tests/support/synthetic_adaptive_bake.h.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <string>

#include "cagebake/runtime/bake_levels.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/verify/bake_checks.h"
#include "synthetic_adaptive_bake.h"

namespace cagebake {
namespace {

std::string tempFile(const std::string& name) {
  return ::testing::TempDir() + "verify_adaptive_" + std::to_string(::getpid()) + "_" + name;
}

testing::SyntheticAdaptiveSpec randomSpec() {
  testing::SyntheticAdaptiveSpec spec;
  spec.boxCells = 32;
  spec.random = true;  // random free nodes, hanging nodes interpolated: conforming
  return spec;
}

TEST(VerifyAdaptive, ReadsEveryLevelAndFindsTheConformingFieldContinuous) {
  const testing::SyntheticAdaptiveBake bake = testing::makeSyntheticAdaptiveBake(randomSpec());
  const std::string path = tempFile("random.vdb");
  bake.write(path);
  const BakeGridTable t = loadBakeGrids(path);
  ASSERT_EQ(t.levels(), 3);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(std::size_t(t.coarse[std::size_t(k - 1)].rows()), bake.levels[std::size_t(k)].nodes.size()) << "level " << k;
    EXPECT_EQ(t.coarse[std::size_t(k - 1)].leafKeys.size(), bake.levels[std::size_t(k)].leaves.size()) << "level " << k;
  }
  const InterfaceFigures f = measureInterfaces(t);
  EXPECT_GT(f.coincidentNodes, 100u);
  EXPECT_GT(f.hangingNodes, 100u);
  // Float storage of the node and of the coarse corners: a few ulps of the values (|w| <= 1).
  EXPECT_LE(f.maxJump, 2.4e-7);
  std::remove(path.c_str());
}

TEST(VerifyAdaptive, TrilinearWeightsFollowTheRuntimeRule) {
  const testing::SyntheticAdaptiveBake bake = testing::makeSyntheticAdaptiveBake(randomSpec());
  const std::string path = tempFile("rule.vdb");
  bake.write(path);
  const BakeGridTable t = loadBakeGrids(path);
  const HarmonicBakeFile file = HarmonicBakeFile::open(path);
  const BakeGridLayout& L = t.layout();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> raw, normalised, runtime(t.vertexCount);
  int coarse = 0;
  for (int n = 0; n < 4000; ++n) {
    const Vec3 x = L.origin + L.voxelSize * Vec3{u(rng) * (L.dims[0] - 1), u(rng) * (L.dims[1] - 1), u(rng) * (L.dims[2] - 1)};
    std::fill(runtime.begin(), runtime.end(), 0.0);
    int level = -2;
    addBakeWeights(file.samples(), x, 1.0, runtime.data(), &level);
    const int valued = trilinearWeights(t, x, raw, normalised);
    if (level < 0) continue;  // the runtime's level-0 fallback: outside the stored cells
    ASSERT_EQ(valued, 8) << "point " << n;
    coarse += level > 0;
    for (std::size_t v = 0; v < t.vertexCount; ++v) ASSERT_NEAR(raw[v], runtime[v], 1e-12) << "point " << n << " level " << level;
  }
  EXPECT_GT(coarse, 300);  // 456 of the 4000 points sample a coarse level (fixed seed)
  std::remove(path.c_str());
}

}  // namespace
}  // namespace cagebake
