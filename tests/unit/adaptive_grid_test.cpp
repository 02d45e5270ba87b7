// The adaptive layout, the composite operator and its multigrid prolongations
// (bake/src/adaptive_layout.h, composite_system.h, composite_prolongation.h; docs/harmonic.md
// "Adaptive levels").
#include <gtest/gtest.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "adaptive_layout.h"
#include "adaptive_test_support.h"
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/laplace_system.h"
#include "composite_prolongation.h"
#include "composite_system.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using harmonic::AdaptiveLayout;
using harmonic::AdaptiveLayoutOptions;
using harmonic::CompositeSystem;
using harmonic::CsrMatrix;
using harmonic::NodeKind;
using harmonic::SampleClass;
using testing::Point;

Cage cageOf(const TriangleMesh& mesh) { return makeCage(mesh, "test"); }

// A sphere of radius r (fine voxels) about c, lattice n^3.
std::function<double(const Point&)> sphere(double cx, double cy, double cz, double r) {
  return [=](const Point& p) {
    return (p[0] - cx) * (p[0] - cx) + (p[1] - cy) * (p[1] - cy) + (p[2] - cz) * (p[2] - cz) - r * r;
  };
}

double entry(const CsrMatrix& a, std::int32_t i, std::int32_t j) {
  for (std::int64_t e = a.rowStart[std::size_t(i)]; e < a.rowStart[std::size_t(i) + 1]; ++e)
    if (a.column[std::size_t(e)] == j) return a.value[std::size_t(e)];
  return 0.0;
}

// Max level with leaves.
int usedLevels(const AdaptiveLayout& layout) {
  int top = 0;
  for (int l = 0; l < layout.levels(); ++l)
    if (layout.leaves[std::size_t(l)].size() > 0) top = l;
  return top + 1;
}

// ---------------------------------------------------------------------------------------------
// (i) An all-level-0 layout is today's uniform system, entry for entry (promotions, thin walls).
TEST(CompositeSystem, AllLevelZeroLayoutIsLaplaceSystemExactly) {
  // The U's limbs (0.05 apart) and the comb's tooth (0.004 wide) are walls thinner than a voxel:
  // segments cut from both ends.
  std::int64_t thinWallCuts = 0;
  for (const auto& mesh : {testing::cubeMesh(), testing::lPrismMesh(), testing::uPrismMesh(), testing::thinCombMesh()}) {
    const Cage cage = cageOf(mesh);
    const BakeDomain d = makeBakeDomain(cage, 20);
    const CageVoxelization vox = voxelizeCage(cage, d);
    const harmonic::LaplaceSystem ref = harmonic::buildLaplaceSystem(vox.system);
    AdaptiveLayoutOptions o;
    o.maxLevels = 1;
    const AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.system, o);
    const CompositeSystem sys = harmonic::buildCompositeSystem(vox.system, layout);
    ASSERT_EQ(sys.unknownCount, ref.unknownCount);
    EXPECT_EQ(sys.nodes.hangingNode.size(), 0u);
    EXPECT_EQ(sys.promotedSamples, ref.promotedSamples);
    EXPECT_EQ(sys.cutCount, ref.cutCount);
    EXPECT_EQ(sys.ignoredCuts, ref.ignoredCuts);
    std::int64_t mismatches = 0;
    for (std::int32_t i = 0; i < ref.unknownCount; ++i) {
      const auto p = sys.position(sys.nodeOfUnknown[std::size_t(i)]);
      mismatches += vox.domain.flatIndex(p[0], p[1], p[2]) != ref.sampleOfUnknown[std::size_t(i)];
      std::int64_t offDiagonals = 0;
      for (int dir = 0; dir < 6; ++dir)
        if (ref.neighbours[std::size_t(6 * i + dir)] >= 0) {
          ++offDiagonals;
          mismatches += entry(sys.matrix, i, ref.neighbours[std::size_t(6 * i + dir)]) != -1.0;
        }
      mismatches += entry(sys.matrix, i, i) != ref.diagonal[std::size_t(i)];  // bitwise
      mismatches += sys.matrix.rowStart[std::size_t(i) + 1] - sys.matrix.rowStart[std::size_t(i)] != offDiagonals + 1;
      mismatches += sys.termStart[std::size_t(i) + 1] != ref.termStart[std::size_t(i) + 1];
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_EQ(sys.termRow, ref.termRow);
    EXPECT_EQ(sys.termWeight, ref.termWeight);  // bitwise
    EXPECT_GT(ref.cutCount, 0);
    for (const harmonic::Cut& c : vox.system.cuts) {
      std::int32_t x, y, z;
      d.coordinates(c.sample, x, y, z);
      int q[3] = {x, y, z};
      q[c.direction >> 1] += (c.direction & 1) ? 1 : -1;
      thinWallCuts += vox.system.classes[std::size_t(c.sample)] == SampleClass::Unknown &&
                      vox.system.classes[std::size_t(d.flatIndex(q[0], q[1], q[2]))] == SampleClass::Unknown;
    }
  }
  EXPECT_GT(thinWallCuts, 0);
}

// (i') With coarse levels inside, every row of the band (level 0 with full-weight edges and no
// hanging neighbour) is still LaplaceSystem's row of the same sample.
TEST(CompositeSystem, BandRowsOfAMultiLevelLayoutAreLaplaceSystemRows) {
  const Cage cage = cageOf(testing::icosphereMesh(2));
  const BakeDomain d = makeBakeDomain(cage, 48);
  const CageVoxelization vox = voxelizeCage(cage, d);
  const harmonic::LaplaceSystem ref = harmonic::buildLaplaceSystem(vox.system);
  AdaptiveLayoutOptions o;
  o.bandWidth = 2;
  const AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.system, o);
  ASSERT_GE(usedLevels(layout), 3);
  const CompositeSystem sys = harmonic::buildCompositeSystem(vox.system, layout);
  std::int64_t compared = 0, mismatches = 0, withCuts = 0;
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
    const std::int32_t n = sys.nodeOfUnknown[std::size_t(i)];
    if (sys.nodes.cornerLevels[std::size_t(n)] != 1) continue;
    const auto p = sys.position(n);
    bool plain = true;
    for (int dir = 0; dir < 6 && plain; ++dir) {
      plain = harmonic::leafEdgeWeight(layout.leaves, 0, p[0], p[1], p[2], dir) == 1.0;
      std::int32_t q[3] = {p[0], p[1], p[2]};
      q[dir >> 1] += (dir & 1) ? 1 : -1;
      const std::int32_t m = sys.nodes.find(q[0], q[1], q[2]);
      plain = plain && m >= 0 && sys.kind[std::size_t(m)] != NodeKind::Hanging;
    }
    if (!plain) continue;
    const std::int32_t r = ref.unknownOfSample[std::size_t(d.flatIndex(p[0], p[1], p[2]))];
    ASSERT_GE(r, 0);
    ++compared;
    withCuts += ref.termStart[std::size_t(r) + 1] > ref.termStart[std::size_t(r)];
    mismatches += entry(sys.matrix, i, i) != ref.diagonal[std::size_t(r)];
    std::int64_t off = 0;
    for (int dir = 0; dir < 6; ++dir) {
      const std::int32_t j = ref.neighbours[std::size_t(6 * r + dir)];
      if (j < 0) continue;
      ++off;
      std::int32_t x, y, z;
      ref.coordinates(j, x, y, z);
      mismatches += entry(sys.matrix, i, sys.unknownOfNode[std::size_t(sys.nodes.find(x, y, z))]) != -1.0;
    }
    mismatches += sys.matrix.rowStart[std::size_t(i) + 1] - sys.matrix.rowStart[std::size_t(i)] != off + 1;
    const std::int64_t t0 = sys.termStart[std::size_t(i)], r0 = ref.termStart[std::size_t(r)];
    const std::int64_t count = ref.termStart[std::size_t(r) + 1] - r0;
    mismatches += sys.termStart[std::size_t(i) + 1] - t0 != count;
    for (std::int64_t t = 0; t < count; ++t)
      mismatches += sys.termRow[std::size_t(t0 + t)] != ref.termRow[std::size_t(r0 + t)] ||
                    sys.termWeight[std::size_t(t0 + t)] != ref.termWeight[std::size_t(r0 + t)];
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(withCuts, 100);
  EXPECT_LT(sys.unknownCount, ref.unknownCount);
  std::printf("icosphere at 48: %d composite unknowns (uniform %d), %lld band rows compared, %lld with cuts\n",
              sys.unknownCount, ref.unknownCount, (long long)compared, (long long)withCuts);
}

// ---------------------------------------------------------------------------------------------
// A graded sphere: several levels, hanging nodes on edges and faces.
struct GradedSphere {
  testing::ImplicitDomain domain;
  AdaptiveLayout layout;
  CompositeSystem system;
};

GradedSphere gradedSphere(int n, int maxLevels, std::vector<std::function<double(const Point&)>> functions,
                          double tinyTheta = 0.0, bool graded = true, int bandWidth = 2, int levelWidth = 0,
                          double gradingC = 0.25) {
  GradedSphere g;
  const double c = 0.5 * (n - 1);
  g.domain = testing::implicitDomain(n, sphere(c + 0.137, c - 0.211, c + 0.071, 0.42 * n), functions, tinyTheta);
  AdaptiveLayoutOptions o;
  o.maxLevels = maxLevels;
  o.bandWidth = bandWidth;
  o.levelWidth = levelWidth;
  if (graded)  // a segment through the interior, as a re-entrant edge would demand
    o.demand = harmonic::gradedSegmentDemand({{{{c - 0.15 * n, c + 0.05 * n, c}}, {{c + 0.05 * n, c - 0.05 * n, c + 0.1 * n}}}},
                                             gradingC, 0.5, maxLevels);
  g.layout = harmonic::buildAdaptiveLayout(g.domain.input, o);
  g.system = harmonic::buildCompositeSystem(g.domain.input, g.layout);
  return g;
}

// (ii) Symmetric (bitwise) and positive definite.
TEST(CompositeSystem, MatrixIsSymmetricPositiveDefinite) {
  const GradedSphere g = gradedSphere(48, 4, {[](const Point&) { return 1.0; }}, 0.0, true, 1);
  const CompositeSystem& sys = g.system;
  ASSERT_GE(usedLevels(g.layout), 3);
  EXPECT_GT(sys.edgeHangingNodes(), 0);
  EXPECT_GT(sys.faceHangingNodes(), 0);
  std::int64_t asymmetric = 0;
  for (std::int32_t i = 0; i < sys.unknownCount; ++i)
    for (std::int64_t e = sys.matrix.rowStart[std::size_t(i)]; e < sys.matrix.rowStart[std::size_t(i) + 1]; ++e)
      asymmetric += entry(sys.matrix, sys.matrix.column[std::size_t(e)], i) != sys.matrix.value[std::size_t(e)];
  EXPECT_EQ(asymmetric, 0);
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(testing::toEigen(sys.matrix));
  EXPECT_EQ(llt.info(), Eigen::Success);
  // Positive diagonal of the factor's D: LLT success is the definiteness test; also the
  // smallest diagonal entry of A is positive.
  double minDiag = 1e300;
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) minDiag = std::min(minDiag, entry(sys.matrix, i, i));
  EXPECT_GT(minDiag, 0.0);
}

// (ii') Inside a uniform region of level l with no hanging node around, a row is 2^l times the
// 7-point stencil (weight 2^l / 4 from each of the 4 cells around each of the 6 edges).
TEST(CompositeSystem, UniformInteriorRowsAreSevenPointStencils) {
  const GradedSphere g = gradedSphere(48, 4, {[](const Point&) { return 1.0; }}, 0.0, false);
  const CompositeSystem& sys = g.system;
  std::vector<std::int64_t> checked(4, 0);
  std::int64_t bad = 0;
  std::vector<std::int64_t> depCount(std::size_t(sys.unknownCount), 0);
  for (std::int32_t r : sys.nodes.constraintNode) ++depCount[std::size_t(sys.unknownOfNode[std::size_t(r)])];
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
    const std::int32_t n = sys.nodeOfUnknown[std::size_t(i)];
    const std::uint16_t mask = sys.nodes.cornerLevels[std::size_t(n)];
    if (mask & (mask - 1)) continue;  // a corner at two levels: an interface
    if (depCount[std::size_t(i)] > 0) continue;
    const int l = __builtin_ctz(mask);
    const auto p = sys.position(n);
    const double s = double(1 << l);
    bool uniform = true;
    std::int32_t nb[6];
    for (int dir = 0; dir < 6 && uniform; ++dir) {
      uniform = harmonic::leafEdgeWeight(g.layout.leaves, l, p[0] >> l, p[1] >> l, p[2] >> l, dir) == s;
      std::int32_t q[3] = {p[0], p[1], p[2]};
      q[dir >> 1] += (dir & 1) ? (1 << l) : -(1 << l);
      const std::int32_t m = sys.nodes.find(q[0], q[1], q[2]);
      uniform = uniform && m >= 0 && sys.kind[std::size_t(m)] == NodeKind::Free;
      nb[dir] = uniform ? sys.unknownOfNode[std::size_t(m)] : -1;
    }
    if (!uniform) continue;
    ++checked[std::size_t(l)];
    bad += entry(sys.matrix, i, i) != 6.0 * s;
    for (int dir = 0; dir < 6; ++dir) bad += entry(sys.matrix, i, nb[dir]) != -s;
    bad += sys.matrix.rowStart[std::size_t(i) + 1] - sys.matrix.rowStart[std::size_t(i)] != 7;
    bad += sys.termStart[std::size_t(i) + 1] != sys.termStart[std::size_t(i)];
  }
  EXPECT_EQ(bad, 0);
  for (int l = 0; l < 3; ++l) EXPECT_GT(checked[std::size_t(l)], 0) << "no uniform interior row at level " << l;
}

// (iii) Linear precision on a graded layout with edge and face hanging nodes: the discrete
// solution of linear Dirichlet data is the linear function, to round-off, at every unknown and at
// every stored node (hanging ones included).
TEST(CompositeSystem, ReproducesLinearFunctionsOnAGradedLayout) {
  const int n = 48;
  const auto f = [n](const Point& p) { return 0.3 + (0.7 * p[0] - 0.2 * p[1] + 0.5 * p[2]) / n; };
  const GradedSphere g = gradedSphere(n, 5, {f}, 0.0, true, 1);
  const CompositeSystem& sys = g.system;
  ASSERT_GE(usedLevels(g.layout), 3);
  ASSERT_GT(sys.edgeHangingNodes(), 0);
  ASSERT_GT(sys.faceHangingNodes(), 0);
  Eigen::VectorXd b(sys.unknownCount);
  sys.assembleRhs(g.domain.values, 0, 1, b.data());
  const Eigen::VectorXd x = testing::solveCholesky(sys.matrix, b);
  std::vector<double> values(std::size_t(sys.nodes.size()));
  sys.expand(x.data(), 1, g.domain.values, 0, values.data());
  double worst = 0.0, worstStored = 0.0;
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
    const auto p = sys.position(sys.nodeOfUnknown[std::size_t(i)]);
    worst = std::max(worst, std::fabs(x[i] - f({double(p[0]), double(p[1]), double(p[2])})));
  }
  for (const auto& s : sys.stored) {
    if (sys.kind[std::size_t(s.node)] == NodeKind::Outside) continue;
    const double v = values[std::size_t(s.node)];
    const Point p{double(s.i << s.level), double(s.j << s.level), double(s.k << s.level)};
    worstStored = std::max(worstStored, std::fabs(v - f(p)));
  }
  // Data of size ~1, a direct solve of a system with 1/theta up to ~1e6: round-off ~1e-13.
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worstStored, 1e-12);
  std::printf("linear precision: %d unknowns, %lld edge / %lld face hanging nodes, max error %.2e (stored %.2e)\n",
              sys.unknownCount, (long long)sys.edgeHangingNodes(), (long long)sys.faceHangingNodes(), worst, worstStored);
}

// ---------------------------------------------------------------------------------------------
// (iv) A harmonic cubic on a sphere converges under refinement of a multi-level layout (3 levels,
// band and level widths scaled with n so that every cell halves). Measured max errors 7.6e-4,
// 2.8e-4, 9.3e-5 at 24, 48, 96 (ratios 2.7, 3.0, rising; the worst point always on a level
// interface); the uniform grid gives 4.2e-4, 1.2e-4, 3.1e-5 (3.5, 3.9). With fixed widths the
// coarsest cells keep their size and the error stalls (7.6e-4, 7.2e-4, 7.3e-4 with band 2 and up
// to 4 levels). The bar: each halving gains more than 2.5x, the last more than 2.8x (order 1.5).
TEST(CompositeSystem, HarmonicCubicConvergesUnderRefinement) {
  std::vector<double> errors;
  for (int n : {24, 48, 96}) {
    const double c = 0.5 * (n - 1), scale = 1.0 / n;
    const auto f = [=](const Point& p) {
      const double x = (p[0] - c) * scale, y = (p[1] - c) * scale;
      return x * x * x - 3.0 * x * y * y;
    };
    const GradedSphere g = gradedSphere(n, 3, {f}, 1e-3, false, n / 12, n / 24);
    const CompositeSystem& sys = g.system;
    Eigen::VectorXd b(sys.unknownCount);
    sys.assembleRhs(g.domain.values, 0, 1, b.data());
    const Eigen::VectorXd x = testing::solveCg(sys.matrix, b);
    double worst = 0.0;
    for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
      const auto p = sys.position(sys.nodeOfUnknown[std::size_t(i)]);
      worst = std::max(worst, std::fabs(x[i] - f({double(p[0]), double(p[1]), double(p[2])})));
    }
    errors.push_back(worst);
    std::printf("x^3 - 3xy^2 on a sphere at n = %d: %d unknowns over %d levels, max error %.3e\n", n, sys.unknownCount,
                usedLevels(g.layout), worst);
  }
  for (std::size_t k = 1; k < errors.size(); ++k) EXPECT_GT(errors[k - 1] / errors[k], 2.5) << "step " << k;
  EXPECT_GT(errors[1] / errors[2], 2.8);
}

// (iv') What the runtime samples (finest level whose cell has all 8 corners stored) is the
// solved field, and it is continuous across level interfaces: on both sides of every coarse
// leaf face that borders finer leaves, the values agree to round-off.
TEST(CompositeSystem, RuntimeSamplingIsContinuousAcrossLevels) {
  const int n = 48;
  const double c = 0.5 * (n - 1);
  const auto f = [=](const Point& p) {
    const double x = (p[0] - c) / n, y = (p[1] - c) / n, z = (p[2] - c) / n;
    return x * y * z + 0.5 * (x * x - z * z);
  };
  const GradedSphere g = gradedSphere(n, 4, {f}, 1e-3, true, 1);
  const CompositeSystem& sys = g.system;
  Eigen::VectorXd b(sys.unknownCount);
  sys.assembleRhs(g.domain.values, 0, 1, b.data());
  const Eigen::VectorXd x = testing::solveCholesky(sys.matrix, b);
  std::vector<double> values(std::size_t(sys.nodes.size()));
  sys.expand(x.data(), 1, g.domain.values, 0, values.data());
  const testing::RuntimeSampler sampler(sys.stored, values, g.layout.levels());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::int64_t faces = 0, missing = 0, wrongLevel = 0;
  double jump = 0.0;
  for (int l = 1; l < g.layout.levels(); ++l) {
    const double s = double(1 << l);
    for (std::uint64_t key : g.layout.leaves[std::size_t(l)].keys) {
      const double o[3] = {harmonic::keyX(key) * s, harmonic::keyY(key) * s, harmonic::keyZ(key) * s};
      for (int dir = 0; dir < 6; ++dir) {
        const int axis = dir >> 1;
        Point p{o[0] + s * u(rng), o[1] + s * u(rng), o[2] + s * u(rng)};
        p[std::size_t(axis)] = o[axis] + ((dir & 1) ? s : 0.0);  // on the face
        Point outside = p;
        outside[std::size_t(axis)] += (dir & 1) ? 1e-9 : -1e-9;
        const int other = harmonic::leafLevelOfFineCell(g.layout, std::int64_t(std::floor(outside[0])),
                                                        std::int64_t(std::floor(outside[1])), std::int64_t(std::floor(outside[2])));
        if (other != l - 1) continue;  // only faces toward finer leaves
        Point inside = p;
        inside[std::size_t(axis)] -= (dir & 1) ? 1e-9 : -1e-9;
        double a = 0, bb = 0;
        int la = -1, lb = -1;
        if (!sampler.sample(inside, a, la) || !sampler.sample(outside, bb, lb)) {
          ++missing;
          continue;
        }
        wrongLevel += la != l || lb != l - 1;
        jump = std::max(jump, std::fabs(a - bb));
        ++faces;
      }
    }
  }
  EXPECT_GT(faces, 100);
  EXPECT_EQ(missing, 0);
  EXPECT_EQ(wrongLevel, 0);
  // 2e-9 apart with |grad u| <~ 0.1 per voxel: ~1e-10 from the slope, anything like the field's
  // discretisation error (~1e-5 here) would be a jump.
  EXPECT_LT(jump, 1e-9);
  std::printf("continuity: %lld interface points, max jump %.2e\n", (long long)faces, jump);
}


// Deterministic: one thread and all threads give the same layout, matrix, terms and prolongations.
TEST(CompositeSystem, IsBitwiseIdenticalForAnyThreadCount) {
  const auto build = [] {
    GradedSphere g = gradedSphere(48, 5, {[](const Point&) { return 1.0; }}, 1e-3);
    return std::make_pair(std::move(g), harmonic::buildCompositeProlongations(g.system, g.layout));
  };
  std::pair<GradedSphere, harmonic::CompositeProlongations> one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = build();
  }
  const auto all = build();
  for (int l = 0; l < one.first.layout.levels(); ++l)
    EXPECT_EQ(one.first.layout.leaves[std::size_t(l)].keys, all.first.layout.leaves[std::size_t(l)].keys);
  EXPECT_EQ(one.first.system.matrix.column, all.first.system.matrix.column);
  EXPECT_EQ(one.first.system.matrix.value, all.first.system.matrix.value);
  EXPECT_EQ(one.first.system.termRow, all.first.system.termRow);
  EXPECT_EQ(one.first.system.termWeight, all.first.system.termWeight);
  ASSERT_EQ(one.second.prolongation.size(), all.second.prolongation.size());
  for (std::size_t k = 0; k < one.second.prolongation.size(); ++k) {
    EXPECT_EQ(one.second.prolongation[k].column, all.second.prolongation[k].column);
    EXPECT_EQ(one.second.prolongation[k].value, all.second.prolongation[k].value);
  }
}

// ---------------------------------------------------------------------------------------------
// (v) 2:1 balance and an exact tiling of the active cells, on several layouts.
TEST(AdaptiveLayout, IsTwoToOneBalancedAndTilesTheActiveCells) {
  std::vector<std::pair<std::string, AdaptiveLayout>> layouts;
  std::vector<harmonic::LaplaceSystemInput> inputs;
  {
    const GradedSphere g = gradedSphere(56, 5, {[](const Point&) { return 1.0; }});
    inputs.push_back(g.domain.input);
    layouts.push_back({"graded sphere", g.layout});
  }
  for (const auto& mesh : {testing::lPrismMesh(), testing::uPrismMesh(), testing::blobMesh(3)}) {
    const Cage cage = cageOf(mesh);
    const BakeDomain d = makeBakeDomain(cage, 40);
    CageVoxelization vox = voxelizeCage(cage, d);
    for (int levelWidth : {0, 1}) {
      AdaptiveLayoutOptions o;
      o.maxLevels = 4;
      o.bandWidth = 1;
      o.levelWidth = levelWidth;
      inputs.push_back(vox.system);
      layouts.push_back({"cage " + std::to_string(cage.vertexCount()) + " levelWidth " + std::to_string(levelWidth),
                         harmonic::buildAdaptiveLayout(vox.system, o)});
    }
  }
  for (std::size_t k = 0; k < layouts.size(); ++k) {
    const AdaptiveLayout& layout = layouts[k].second;
    const auto& in = inputs[k];
    SCOPED_TRACE(layouts[k].first);
    EXPECT_EQ(harmonic::countBalanceViolations(layout), 0);
    std::int64_t uncovered = 0, overlapping = 0, coveredInactive = 0;
    for (int z = 0; z + 1 < in.nz; ++z)
      for (int y = 0; y + 1 < in.ny; ++y)
        for (int x = 0; x + 1 < in.nx; ++x) {
          bool active = false;
          for (int c = 0; c < 8; ++c)
            active |= in.classes[std::size_t((x + (c & 1)) + std::int64_t(in.nx) * ((y + ((c >> 1) & 1)) + std::int64_t(in.ny) * (z + (c >> 2))))] ==
                      SampleClass::Unknown;
          int covering = 0;
          for (int l = 0; l < layout.levels(); ++l) covering += layout.leaves[std::size_t(l)].contains(x >> l, y >> l, z >> l);
          uncovered += active && covering == 0;
          coveredInactive += !active && covering > 0;
          overlapping += covering > 1;
        }
    EXPECT_EQ(uncovered, 0);
    EXPECT_EQ(overlapping, 0);
    EXPECT_EQ(coveredInactive, 0);
    EXPECT_GE(usedLevels(layout), 3);
  }
}

// (a) The band: no leaf of level >= 1 within bandWidth fine voxels of a boundary cell.
TEST(AdaptiveLayout, KeepsTheBandAtLevelZero) {
  const Cage cage = cageOf(testing::lPrismMesh());
  const BakeDomain d = makeBakeDomain(cage, 48);
  const CageVoxelization vox = voxelizeCage(cage, d);
  for (int band : {1, 3}) {
    AdaptiveLayoutOptions o;
    o.bandWidth = band;
    const AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.system, o);
    const auto& in = vox.system;
    std::int64_t violations = 0;
    for (int z = 0; z + 1 < in.nz; ++z)
      for (int y = 0; y + 1 < in.ny; ++y)
        for (int x = 0; x + 1 < in.nx; ++x) {
          bool unknown = false, other = false;
          for (int c = 0; c < 8; ++c) {
            const bool u = in.classes[std::size_t(d.flatIndex(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2)))] == SampleClass::Unknown;
            unknown |= u;
            other |= !u;
          }
          if (!(unknown && other)) continue;  // a boundary cell
          for (int dz = -band; dz <= band; ++dz)
            for (int dy = -band; dy <= band; ++dy)
              for (int dx = -band; dx <= band; ++dx) violations += harmonic::leafLevelOfFineCell(layout, x + dx, y + dy, z + dz) > 0;
        }
    EXPECT_EQ(violations, 0) << "band " << band;
  }
}

// (b) with levelGrowth: every fine cell of a level-l leaf (l >= 1) is more than t_{l-1} fine voxels
// (Chebyshev, between cells) from every boundary cell, t_0 = band, t_l = ceil(growth t_{l-1});
// the distances are an exact 26-neighbour BFS over the fine cells, independent of the layout's
// dilations. Growth must also move the levels outward (fewer coarse leaves than without).
TEST(AdaptiveLayout, LevelGrowthKeepsEachLevelFartherOut) {
  const Cage cage = cageOf(testing::lPrismMesh());
  const BakeDomain d = makeBakeDomain(cage, 64);
  const CageVoxelization vox = voxelizeCage(cage, d);
  const auto& in = vox.system;
  const int cx = in.nx - 1, cy = in.ny - 1, cz = in.nz - 1;
  auto cell = [&](int x, int y, int z) { return std::size_t(x + std::int64_t(cx) * (y + std::int64_t(cy) * z)); };
  std::vector<int> dist(std::size_t(cx) * cy * cz, -1);
  std::vector<std::array<int, 3>> front;
  for (int z = 0; z < cz; ++z)
    for (int y = 0; y < cy; ++y)
      for (int x = 0; x < cx; ++x) {
        bool unknown = false, other = false;
        for (int c = 0; c < 8; ++c) {
          const bool u = in.classes[std::size_t(d.flatIndex(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2)))] == SampleClass::Unknown;
          unknown |= u;
          other |= !u;
        }
        if (unknown && other) dist[cell(x, y, z)] = 0, front.push_back({x, y, z});
      }
  for (int r = 1; !front.empty(); ++r) {
    std::vector<std::array<int, 3>> next;
    for (const auto& p : front)
      for (int n = 0; n < 27; ++n) {
        const int x = p[0] + n % 3 - 1, y = p[1] + (n / 3) % 3 - 1, z = p[2] + n / 9 - 1;
        if (x < 0 || y < 0 || z < 0 || x >= cx || y >= cy || z >= cz || dist[cell(x, y, z)] >= 0) continue;
        dist[cell(x, y, z)] = r;
        next.push_back({x, y, z});
      }
    front.swap(next);
  }
  AdaptiveLayoutOptions plain;
  plain.maxLevels = 4;
  plain.bandWidth = 2;
  AdaptiveLayoutOptions grown = plain;
  grown.levelGrowth = 4.0;
  const AdaptiveLayout a = harmonic::buildAdaptiveLayout(in, plain), b = harmonic::buildAdaptiveLayout(in, grown);
  const int t[4] = {2, 8, 32, 128};
  std::int64_t violations = 0, coarse = 0;
  for (int z = 0; z < cz; ++z)
    for (int y = 0; y < cy; ++y)
      for (int x = 0; x < cx; ++x) {
        const int l = harmonic::leafLevelOfFineCell(b, x, y, z);
        coarse += l >= 2;
        violations += l >= 1 && dist[cell(x, y, z)] <= t[l - 1];
      }
  EXPECT_EQ(violations, 0);
  EXPECT_GT(coarse, 0) << "no level-2 leaf: the test would not see level 2's threshold";
  EXPECT_EQ(harmonic::countBalanceViolations(b), 0);
  EXPECT_LT(b.leaves[2].size() + b.leaves[3].size(), a.leaves[2].size() + a.leaves[3].size());
  EXPECT_GT(b.leaves[0].size(), a.leaves[0].size() - 1);
}

// Rule (f), thinCells K: every fine cell of a level-l leaf (l >= 1) lies on axis chords of at least
// K 2^l fine cells along x, y and z, the chords computed here by scanning every line of fine cells
// for runs of active non-boundary cells (independent of interiorChords); without the rule the
// same layout has coarse leaves in the T prism's thin fin (so the test sees the rule), and a cube,
// thick everywhere, gets exactly the same leaves with and without it.
TEST(AdaptiveLayout, ThinCellsKeepsCoarseLevelsOutOfThinParts) {
  const int K = 4;
  const auto chordViolations = [&](const AdaptiveLayout& layout, const harmonic::LaplaceSystemInput& in) {
    const std::int64_t cx = in.nx - 1, cy = in.ny - 1, cz = in.nz - 1;
    const auto cellOf = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return x + cx * (y + cy * z); };
    std::vector<std::int8_t> kind(std::size_t(cx * cy * cz));  // 0 inactive, 1 interior, 2 boundary
    for (std::int64_t z = 0; z < cz; ++z)
      for (std::int64_t y = 0; y < cy; ++y)
        for (std::int64_t x = 0; x < cx; ++x) {
          bool unknown = false, other = false;
          for (int c = 0; c < 8; ++c) {
            const std::int64_t s = (x + (c & 1)) + in.nx * ((y + ((c >> 1) & 1)) + in.ny * (z + (c >> 2)));
            const bool u = in.classes[std::size_t(s)] == SampleClass::Unknown;
            unknown |= u;
            other |= !u;
          }
          kind[std::size_t(cellOf(x, y, z))] = std::int8_t(unknown ? (other ? 2 : 1) : 0);
        }
    std::vector<std::int64_t> shortest(kind.size(), std::numeric_limits<std::int64_t>::max());
    const std::int64_t extent[3] = {cx, cy, cz};
    for (int axis = 0; axis < 3; ++axis) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      for (std::int64_t v = 0; v < extent[a2]; ++v)
        for (std::int64_t u = 0; u < extent[a1]; ++u)
          for (std::int64_t t = 0; t < extent[axis];) {
            std::int64_t p[3];
            p[axis] = t, p[a1] = u, p[a2] = v;
            if (kind[std::size_t(cellOf(p[0], p[1], p[2]))] != 1) {
              ++t;
              continue;
            }
            std::int64_t e = t;
            for (; e < extent[axis]; ++e) {
              p[axis] = e;
              if (kind[std::size_t(cellOf(p[0], p[1], p[2]))] != 1) break;
            }
            for (std::int64_t w = t; w < e; ++w) {
              p[axis] = w;
              auto& s = shortest[std::size_t(cellOf(p[0], p[1], p[2]))];
              s = std::min(s, e - t);
            }
            t = e;
          }
    }
    std::int64_t violations = 0, coarseCells = 0;
    for (std::int64_t z = 0; z < cz; ++z)
      for (std::int64_t y = 0; y < cy; ++y)
        for (std::int64_t x = 0; x < cx; ++x) {
          const int l = harmonic::leafLevelOfFineCell(layout, x, y, z);
          if (l < 1) continue;
          ++coarseCells;
          violations += shortest[std::size_t(cellOf(x, y, z))] < (std::int64_t(K) << l);
        }
    return std::make_pair(violations, coarseCells);
  };
  AdaptiveLayoutOptions plain;
  plain.maxLevels = 4;
  plain.bandWidth = 2;
  AdaptiveLayoutOptions thin = plain;
  thin.thinCells = K;
  // A T prism: a base 2 x 0.9 and a fin 0.5 wide and 1.1 high, 2 deep (fin ~16 fine voxels at 64).
  const Cage t = cageOf(testing::extrudePolygon({{0, 0}, {2, 0}, {2, 0.9}, {1.25, 0.9}, {1.25, 2}, {0.75, 2}, {0.75, 0.9}, {0, 0.9}}, 2.0));
  const CageVoxelization tv = voxelizeCage(t, makeBakeDomain(t, 64));
  const AdaptiveLayout a = harmonic::buildAdaptiveLayout(tv.system, plain), b = harmonic::buildAdaptiveLayout(tv.system, thin);
  const auto [before, coarseBefore] = chordViolations(a, tv.system);
  const auto [after, coarseAfter] = chordViolations(b, tv.system);
  EXPECT_GT(before, 0) << "no coarse cell in a thin part without the rule: the test would not see it";
  EXPECT_EQ(after, 0);
  EXPECT_GT(coarseAfter, 0) << "the rule left no coarse leaf at all";
  EXPECT_LE(coarseAfter, coarseBefore);
  EXPECT_GT(b.leafCount(), a.leafCount()) << "the rule must split the thin parts' coarse leaves";
  EXPECT_EQ(harmonic::countBalanceViolations(b), 0);
  // Both tile the same active cells.
  const auto covered = [](const AdaptiveLayout& l) {
    std::int64_t n = 0;
    for (int v = 0; v < l.levels(); ++v) n += l.leaves[std::size_t(v)].size() << (3 * v);
    return n;
  };
  EXPECT_EQ(covered(a), covered(b));
  // The chords the layout used are the scan's: every returned chord is interior and bounded.
  for (const harmonic::AxisChord& c : harmonic::interiorChords(harmonic::SystemInputView::of(tv.system), 64))
    EXPECT_TRUE(c.length >= 1 && c.length < 64 && c.axis >= 0 && c.axis < 3);
  // A cube at 64 is thick everywhere: the same leaves.
  const Cage cube = cageOf(testing::cubeMesh());
  const CageVoxelization cv = voxelizeCage(cube, makeBakeDomain(cube, 64));
  const AdaptiveLayout c0 = harmonic::buildAdaptiveLayout(cv.system, plain), c1 = harmonic::buildAdaptiveLayout(cv.system, thin);
  for (int l = 0; l < plain.maxLevels; ++l) EXPECT_EQ(c0.leaves[std::size_t(l)].keys, c1.leaves[std::size_t(l)].keys) << "level " << l;
  std::printf("thin cells %d: T prism leaves %lld -> %lld, fine cells in coarse leaves %lld -> %lld, %lld of them in thin parts before\n",
              K, static_cast<long long>(a.leafCount()), static_cast<long long>(b.leafCount()), static_cast<long long>(coarseBefore),
              static_cast<long long>(coarseAfter), static_cast<long long>(before));
}

// (c) Grading toward a segment: a fine cell whose centre is within c 4^(l+1) fine voxels of the
// segment lies in a leaf of level <= l (mu = 1/2), and grading adds levels away from it.
TEST(AdaptiveLayout, GradesTowardSegments) {
  const int n = 64;
  const GradedSphere plain = gradedSphere(n, 5, {[](const Point&) { return 1.0; }}, 1e-3, false);
  const double c = 0.5 * (n - 1), k = 0.5;
  const std::array<double, 3> a{c - 10, c + 2, c - 6}, b{c + 8, c - 4, c + 9};
  AdaptiveLayoutOptions o;
  o.maxLevels = 5;
  o.bandWidth = 2;
  o.demand = harmonic::gradedSegmentDemand({{a, b}}, k, 0.5, o.maxLevels);
  const AdaptiveLayout graded = harmonic::buildAdaptiveLayout(plain.domain.input, o);
  EXPECT_EQ(harmonic::countBalanceViolations(graded), 0);
  const auto distance = [&](const Point& p) {
    double ab2 = 0, t = 0;
    for (int i = 0; i < 3; ++i) {
      ab2 += (b[i] - a[i]) * (b[i] - a[i]);
      t += (p[i] - a[i]) * (b[i] - a[i]);
    }
    t = std::clamp(t / ab2, 0.0, 1.0);
    double d2 = 0;
    for (int i = 0; i < 3; ++i) d2 += std::pow(p[i] - (a[i] + t * (b[i] - a[i])), 2);
    return std::sqrt(d2);
  };
  std::int64_t tooCoarse = 0, checked = 0, finer = 0;
  for (int z = 0; z + 1 < n; ++z)
    for (int y = 0; y + 1 < n; ++y)
      for (int x = 0; x + 1 < n; ++x) {
        const int level = harmonic::leafLevelOfFineCell(graded, x, y, z);
        if (level < 0) continue;
        const double r = distance({x + 0.5, y + 0.5, z + 0.5});
        for (int l = 0; l + 1 < o.maxLevels; ++l)
          if (r < k * std::pow(4.0, l + 1)) {
            ++checked;
            tooCoarse += level > l;
            break;
          }
        finer += level < harmonic::leafLevelOfFineCell(plain.layout, x, y, z);
      }
  EXPECT_EQ(tooCoarse, 0);
  EXPECT_GT(checked, 1000);
  EXPECT_GT(finer, 1000);
}

// (vi) Growth: from N to 2N on a sphere-like cage the unknowns grow like the surface (4x), far
// below the uniform grid's 8x.
TEST(AdaptiveLayout, UnknownsGrowLikeTheSurface) {
  const Cage cage = cageOf(testing::icosphereMesh(2));
  std::vector<double> adaptive, uniform;
  for (int n : {64, 128}) {
    const BakeDomain d = makeBakeDomain(cage, n);
    const CageVoxelization vox = voxelizeCage(cage, d);
    const auto t0 = std::chrono::steady_clock::now();
    AdaptiveLayoutOptions o;
    o.maxLevels = 6;
    const AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.system, o);
    const auto t1 = std::chrono::steady_clock::now();
    const CompositeSystem sys = harmonic::buildCompositeSystem(vox.system, layout);
    const auto t2 = std::chrono::steady_clock::now();
    adaptive.push_back(sys.unknownCount);
    uniform.push_back(double(vox.insideSamples));
    std::printf("icosphere at %d: %d unknowns (uniform %lld), leaves per level:", n, sys.unknownCount,
                (long long)vox.insideSamples);
    for (const auto& l : layout.leaves) std::printf(" %lld", (long long)l.size());
    std::printf("; layout %.2f s, system %.2f s\n", std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
  }
  const double ratio = adaptive[1] / adaptive[0];
  std::printf("growth 64 -> 128: adaptive %.2fx, uniform %.2fx\n", ratio, uniform[1] / uniform[0]);
  EXPECT_LT(ratio, 5.0);
  EXPECT_GT(uniform[1] / uniform[0], 7.0);
}

// ---------------------------------------------------------------------------------------------
// (vii) Prolongations: exact for linear functions; Galerkin products symmetric, and positive
// definite with independent columns.
const auto linearOfKey = [](std::uint64_t key) {  // integer coefficients: exact in double
  return 3.0 + 2.0 * harmonic::keyX(key) - 5.0 * harmonic::keyY(key) + 7.0 * harmonic::keyZ(key);
};

// Rows of P whose weights sum to 1 and reproduce the linear function (bitwise), and the others.
void checkLinearRows(const harmonic::CompositeProlongations& mg, std::size_t k, std::int64_t& exact,
                     std::int64_t& lossy, std::int64_t& wrong) {
  const CsrMatrix& p = mg.prolongation[k];
  exact = lossy = wrong = 0;
  for (std::int32_t r = 0; r < p.rows; ++r) {
    double v = 0.0, sum = 0.0;
    bool sorted = true;
    for (std::int64_t e = p.rowStart[std::size_t(r)]; e < p.rowStart[std::size_t(r) + 1]; ++e) {
      v += p.value[std::size_t(e)] * linearOfKey(mg.unknownKeys[k + 1][std::size_t(p.column[std::size_t(e)])]);
      sum += p.value[std::size_t(e)];
      sorted = sorted && (e == p.rowStart[std::size_t(r)] || p.column[std::size_t(e)] > p.column[std::size_t(e) - 1]);
    }
    if (!sorted || sum > 1.0) ++wrong;
    else if (sum < 1.0) ++lossy;
    else if (v == linearOfKey(mg.unknownKeys[k][std::size_t(r)])) ++exact;
    else ++wrong;
  }
}

Eigen::SparseMatrix<double> galerkin(const Eigen::SparseMatrix<double>& a, const CsrMatrix& p) {
  const Eigen::SparseMatrix<double> pe = testing::toEigen(p);
  return Eigen::SparseMatrix<double>(pe.transpose()) * a * pe;
}

double asymmetry(const Eigen::SparseMatrix<double>& a) {
  return Eigen::SparseMatrix<double>(a - Eigen::SparseMatrix<double>(a.transpose())).norm() / a.norm();
}

TEST(CompositeProlongation, SupportColumnsReproduceLinearFunctionsExactly) {
  const GradedSphere g = gradedSphere(56, 5, {[](const Point&) { return 1.0; }});
  const harmonic::CompositeProlongations mg =
      harmonic::buildCompositeProlongations(g.system, g.layout, 0, harmonic::CoarseUnknowns::Support);
  ASSERT_EQ(mg.prolongation.size(), 4u);
  ASSERT_EQ(mg.unknownKeys[0].size(), std::size_t(g.system.unknownCount));
  Eigen::SparseMatrix<double> a = testing::toEigen(g.system.matrix);
  for (std::size_t k = 0; k < mg.prolongation.size(); ++k) {
    SCOPED_TRACE("level " + std::to_string(k));
    const CsrMatrix& p = mg.prolongation[k];
    ASSERT_EQ(std::size_t(p.rows), mg.unknownKeys[k].size());
    ASSERT_EQ(std::size_t(p.cols), mg.unknownKeys[k + 1].size());
    EXPECT_LT(p.cols, p.rows);
    EXPECT_EQ(mg.droppedEntries[k], 0);
    std::int64_t exact, lossy, wrong;
    checkLinearRows(mg, k, exact, lossy, wrong);
    EXPECT_EQ(exact, p.rows);
    a = galerkin(a, p);
    EXPECT_LT(asymmetry(a), 1e-14);
    std::printf("support: MG level %zu: %d unknowns -> %d\n", k, p.rows, p.cols);
  }
}

TEST(CompositeProlongation, IndependentColumnsKeepEveryGalerkinLevelPositiveDefinite) {
  std::vector<std::pair<std::string, GradedSphere>> cases;
  cases.push_back({"sphere 56", gradedSphere(56, 5, {[](const Point&) { return 1.0; }})});
  cases.push_back({"sphere 40", gradedSphere(40, 5, {[](const Point&) { return 1.0; }}, 0.0, true, 2, 0, 0.5)});
  cases.push_back({"thin slab", {}});
  {  // a slab 3 voxels thick: thinner than every coarse cell
    GradedSphere& s = cases.back().second;
    s.domain = testing::implicitDomain(40, [](const Point& p) { return std::fabs(p[2] - 19.6) - 1.7; },
                                       {[](const Point&) { return 1.0; }}, 1e-3);
    AdaptiveLayoutOptions o;
    o.bandWidth = 1;
    s.layout = harmonic::buildAdaptiveLayout(s.domain.input, o);
    s.system = harmonic::buildCompositeSystem(s.domain.input, s.layout);
  }
  for (const auto& [name, g] : cases) {
    SCOPED_TRACE(name);
    const harmonic::CompositeProlongations mg = harmonic::buildCompositeProlongations(g.system, g.layout, 5);
    Eigen::SparseMatrix<double> a = testing::toEigen(g.system.matrix);
    for (std::size_t k = 0; k < mg.prolongation.size(); ++k) {
      SCOPED_TRACE("level " + std::to_string(k));
      std::int64_t exact, lossy, wrong;
      checkLinearRows(mg, k, exact, lossy, wrong);
      EXPECT_EQ(lossy, 0);  // every row sums to 1
      EXPECT_LT(double(wrong), 0.25 * mg.prolongation[k].rows);  // moved weights: near the boundary only
      a = galerkin(a, mg.prolongation[k]);
      EXPECT_LT(asymmetry(a), 1e-14);
      Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(a);
      EXPECT_EQ(llt.info(), Eigen::Success);
      std::printf("%s: MG level %zu: %d unknowns -> %d, %lld rows not linear-exact (%lld weights moved)\n", name.c_str(),
                  k, mg.prolongation[k].rows, mg.prolongation[k].cols, (long long)wrong, (long long)mg.droppedEntries[k]);
    }
  }
}

// The hierarchy of csr_matrix.h carries the system's matrix and the same prolongations.
TEST(CompositeProlongation, HierarchyCarriesMatrixAndProlongations) {
  const GradedSphere g = gradedSphere(32, 4, {[](const Point&) { return 1.0; }}, 1e-3, false);
  const harmonic::CompositeHierarchy h = harmonic::buildCompositeHierarchy(g.system, g.layout);
  EXPECT_EQ(h.matrix.value, g.system.matrix.value);
  ASSERT_EQ(h.prolongation.size(), 3u);
  EXPECT_EQ(h.prolongation[0].rows, g.system.unknownCount);
  for (std::size_t k = 1; k < h.prolongation.size(); ++k) EXPECT_EQ(h.prolongation[k].rows, h.prolongation[k - 1].cols);
}

// ---------------------------------------------------------------------------------------------
TEST(AdaptiveLayout, RejectsBadOptionsAndMismatchedInputs) {
  const GradedSphere g = gradedSphere(16, 3, {[](const Point&) { return 1.0; }}, 1e-3, false);
  AdaptiveLayoutOptions o;
  o.maxLevels = 0;
  EXPECT_THROW(harmonic::buildAdaptiveLayout(g.domain.input, o), std::invalid_argument);
  o.maxLevels = 3;
  o.bandWidth = 0;
  EXPECT_THROW(harmonic::buildAdaptiveLayout(g.domain.input, o), std::invalid_argument);
  o.bandWidth = 2;
  o.demand.push_back({{5, 5, 5}, {4, 5, 5}, 0});
  EXPECT_THROW(harmonic::buildAdaptiveLayout(g.domain.input, o), std::invalid_argument);
  EXPECT_THROW(harmonic::gradedSegmentDemand({}, 0.0, 0.5, 3), std::invalid_argument);
  EXPECT_THROW(harmonic::gradedSegmentDemand({}, 1.0, 1.0, 3), std::invalid_argument);
  harmonic::LaplaceSystemInput other = g.domain.input;
  other.nx = other.ny = other.nz = 15;
  other.classes.resize(15 * 15 * 15);
  EXPECT_THROW(harmonic::buildCompositeSystem(other, g.layout), std::invalid_argument);
  // A layout built without the cuts' band (another input's) loses cuts: refused, not mis-assembled.
  const GradedSphere big = gradedSphere(16, 3, {[](const Point&) { return 1.0; }}, 1e-3, false);
  harmonic::LaplaceSystemInput shrunk = big.domain.input;
  for (auto& c : shrunk.classes) c = SampleClass::Outside;
  const AdaptiveLayout empty = harmonic::buildAdaptiveLayout(shrunk, AdaptiveLayoutOptions{});
  EXPECT_THROW(harmonic::buildCompositeSystem(big.domain.input, empty), std::invalid_argument);
}

}  // namespace
}  // namespace cagebake
