// Limiting rows to K influences (runtime/influence_limit.h): the fit keeps a partition of
// unity with non-negative weights, never reproduces the point worse than top-K
// renormalisation, follows affine poses better, leaves short rows alone, is what
// bind --max-influences gives, and does not depend on the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/deformer.h"
#include "cagebake/runtime/influence_limit.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using testing::TestBake;
using testing::testBake;

// |sum w_i c_i - x| of row p.
double linearResidual(const SparseRows& w, std::size_t p, const std::vector<Vec3>& cage, const Vec3& x) {
  Vec3 s{};
  for (auto e = w.offsets[p]; e < w.offsets[p + 1]; ++e) s += w.values[e] * cage[w.columns[e]];
  return norm(s - x);
}

BoundWeights blobWeights(std::size_t count) {
  const TestBake& b = testBake("blob162", testing::blobMesh(3), 24);
  PolygonMesh model;
  model.points = testing::samplePoints(b.cage, count, true, 0.0, 31);
  return bindHarmonic(b.file, std::move(model), HarmonicBindOptions{});
}

TEST(InfluenceLimit, FitKeepsAPartitionOfUnityWithNonNegativeWeightsOnTheLargest) {
  const BoundWeights full = blobWeights(400);
  for (int k : {1, 4, 8, 16}) {
    const SparseRows fit = limitInfluences(full, k, InfluenceChoice::Fit);
    const SparseRows top = limitInfluences(full, k, InfluenceChoice::Largest);
    ASSERT_EQ(fit.rows(), full.vertexWeights.rows());
    for (std::size_t p = 0; p < fit.rows(); ++p) {
      const auto n = fit.offsets[p + 1] - fit.offsets[p];
      ASSERT_GE(n, 1u);
      ASSERT_LE(n, std::size_t(k));
      double sum = 0.0;
      for (auto e = fit.offsets[p]; e < fit.offsets[p + 1]; ++e) {
        EXPECT_GT(fit.values[e], 0.0);
        if (e > fit.offsets[p]) {
          EXPECT_LT(fit.columns[e - 1], fit.columns[e]);
        }
        // Every fitted column is one of the K largest (top-K's support).
        EXPECT_TRUE(std::binary_search(top.columns.begin() + std::ptrdiff_t(top.offsets[p]),
                                       top.columns.begin() + std::ptrdiff_t(top.offsets[p + 1]), fit.columns[e]));
        sum += fit.values[e];
      }
      EXPECT_NEAR(sum, 1.0, 1e-14);
    }
  }
}

// The QP's objective at top-K's weights is top-K's residual alone, so the minimiser's residual
// cannot be larger (to rounding).
TEST(InfluenceLimit, FitNeverReproducesThePointWorseThanTopK) {
  const BoundWeights full = blobWeights(400);
  for (int k : {2, 4, 8}) {
    const SparseRows fit = limitInfluences(full, k, InfluenceChoice::Fit);
    const SparseRows top = limitInfluences(full, k, InfluenceChoice::Largest);
    double fitMax = 0.0, topMax = 0.0;
    for (std::size_t p = 0; p < fit.rows(); ++p) {
      const Vec3& x = full.model.points[p];
      const double rf = linearResidual(fit, p, full.cageVertices, x), rt = linearResidual(top, p, full.cageVertices, x);
      EXPECT_LE(rf, rt + 1e-12) << "point " << p << " K " << k;
      fitMax = std::max(fitMax, rf);
      topMax = std::max(topMax, rt);
    }
    EXPECT_LT(fitMax, topMax) << "K " << k;
  }
}

TEST(InfluenceLimit, FitFollowsAnAffinePoseBetterThanTopK) {
  BoundWeights full = blobWeights(600);
  auto affine = [](const Vec3& v) { return Vec3{1.3 * v.x + 0.2 * v.y, v.y - 0.3 * v.z, 0.8 * v.z + 0.1 * v.x} + Vec3{1, 2, 3}; };
  std::vector<Vec3> posed;
  for (const Vec3& c : full.cageVertices) posed.push_back(affine(c));
  for (int k : {4, 8}) {
    double worst[2] = {0.0, 0.0};
    for (int choice = 0; choice < 2; ++choice) {
      BoundWeights cut = full;
      cut.vertexWeights = limitInfluences(full, k, choice == 0 ? InfluenceChoice::Fit : InfluenceChoice::Largest);
      std::vector<Vec3> out;
      deformModel(cut, posed, out);
      for (std::size_t p = 0; p < out.size(); ++p) worst[choice] = std::max(worst[choice], norm(out[p] - affine(cut.model.points[p])));
    }
    // Measured 0.96x at K = 4 (few points have x inside the hull of their 4 largest), 0.70x at 8.
    EXPECT_LT(worst[0], (k == 4 ? 1.0 : 0.8) * worst[1]) << "K " << k << ": fit " << worst[0] << ", top-K " << worst[1];
  }
}

TEST(InfluenceLimit, RowsWithAtMostKEntriesAreUnchanged) {
  const std::vector<Vec3> cage = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::uint32_t cols[3] = {0, 2, 3};
  const double vals[3] = {0.5, 0.3, 0.2};
  std::uint32_t outCols[3];
  double outVals[3];
  InfluenceLimitWorkspace ws;
  for (int k : {3, 4}) {
    ASSERT_EQ(limitRowInfluences(cage, 1.0, Vec3{0.1, 0.2, 0.3}, cols, vals, 3, k, InfluenceChoice::Fit, outCols, outVals, ws), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(outCols[i], cols[i]);
      EXPECT_EQ(outVals[i], vals[i]);
    }
  }
  EXPECT_THROW(limitRowInfluences(cage, 1.0, Vec3{}, cols, vals, 3, 0, InfluenceChoice::Fit, outCols, outVals, ws),
               std::invalid_argument);
}

// Four cage vertices around x carry the largest weights; a fifth, far away, took 0.1 of the
// first one's. Renormalising the four misses x by ~0.05; the fit on them (length scale the
// tetrahedron's diagonal) restores it to within a few percent of that, the closeness term's
// share (kFitCloseness against (|c - x| / L)^2 ~ 0.3).
TEST(InfluenceLimit, FitRestoresLinearPrecisionOnASupportAroundThePoint) {
  const std::vector<Vec3> cage = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {10, 10, 10}};
  const Vec3 x{0.2, 0.25, 0.3};
  const double vals[5] = {0.25 - 0.1, 0.2, 0.25, 0.3, 0.1};  // barycentric in the tetrahedron, then 0.1 moved
  const std::uint32_t cols[5] = {0, 1, 2, 3, 4};
  std::uint32_t outCols[4], topCols[4];
  double outVals[4], topVals[4];
  InfluenceLimitWorkspace ws;
  const double L = std::sqrt(3.0);
  const std::size_t n = limitRowInfluences(cage, L, x, cols, vals, 5, 4, InfluenceChoice::Fit, outCols, outVals, ws);
  ASSERT_EQ(limitRowInfluences(cage, L, x, cols, vals, 5, 4, InfluenceChoice::Largest, topCols, topVals, ws), 4u);
  ASSERT_EQ(n, 4u);
  Vec3 fit{}, top{};
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(outCols[i], std::uint32_t(i));
    EXPECT_GT(outVals[i], 0.0);
    sum += outVals[i];
    fit += outVals[i] * cage[outCols[i]];
    top += topVals[i] * cage[topCols[i]];
  }
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_GT(norm(top - x), 0.04);
  EXPECT_LT(norm(fit - x), 0.05 * norm(top - x));
}

TEST(InfluenceLimit, BindMaxInfluencesIsTheFitOfTheFullBind) {
  const TestBake& b = testBake("blob162", testing::blobMesh(3), 24);
  PolygonMesh model;
  model.points = testing::samplePoints(b.cage, 300, true, 0.0, 32);
  const BoundWeights full = bindHarmonic(b.file, model, HarmonicBindOptions{});
  HarmonicBindOptions eight;
  eight.maxInfluences = 8;  // the default choice, auto: the fit (162 >= 4 x 8 cage vertices)
  const BoundWeights bound = bindHarmonic(b.file, model, eight);
  const SparseRows fit = limitInfluences(full, 8, InfluenceChoice::Fit);
  ASSERT_EQ(bound.vertexWeights.offsets, fit.offsets);
  ASSERT_EQ(bound.vertexWeights.columns, fit.columns);
  for (std::size_t e = 0; e < fit.values.size(); ++e) EXPECT_NEAR(bound.vertexWeights.values[e], fit.values[e], 1e-12);
}

// Auto (the default of bind and export) is the fit where the cage has >= 4K vertices, else
// top-K, row for row: bitwise the rows of the choice it resolves to.
TEST(InfluenceLimit, AutoIsTheFitOnLargeCagesAndTopKOnSmallOnes) {
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Auto, 118, 8), InfluenceChoice::Fit);
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Auto, 32, 8), InfluenceChoice::Fit);
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Auto, 31, 8), InfluenceChoice::Largest);
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Auto, 12, 4), InfluenceChoice::Largest);
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Fit, 8, 4), InfluenceChoice::Fit);
  EXPECT_EQ(resolveInfluenceChoice(InfluenceChoice::Largest, 500, 4), InfluenceChoice::Largest);
  EXPECT_EQ(influenceChoiceNamed("auto"), InfluenceChoice::Auto);
  EXPECT_STREQ(influenceChoiceName(influenceChoiceNamed("largest")), "largest");
  EXPECT_THROW(influenceChoiceNamed("best"), std::invalid_argument);
  const BoundWeights full = blobWeights(300);  // 162 cage vertices: fit up to K = 40
  for (int k : {8, 40, 41, 48}) {
    const SparseRows a = limitInfluences(full, k);
    const SparseRows b = limitInfluences(full, k, k <= 40 ? InfluenceChoice::Fit : InfluenceChoice::Largest);
    EXPECT_EQ(a.offsets, b.offsets) << "K " << k;
    EXPECT_EQ(a.columns, b.columns) << "K " << k;
    EXPECT_EQ(a.values, b.values) << "K " << k;
  }
}

TEST(InfluenceLimit, ResultDoesNotDependOnTheThreadCount) {
  const BoundWeights full = blobWeights(3000);
  SparseRows one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = limitInfluences(full, 8, InfluenceChoice::Fit);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = limitInfluences(full, 8, InfluenceChoice::Fit);
  }
  EXPECT_EQ(one.offsets, two.offsets);
  EXPECT_EQ(one.columns, two.columns);
  ASSERT_EQ(one.values.size(), two.values.size());
  EXPECT_EQ(std::memcmp(one.values.data(), two.values.data(), one.values.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace cagebake
