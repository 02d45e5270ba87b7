// Harmonic solver core (laplace_system.h, mgpcg.h) on analytic domains, no mesh code: the
// samples of an n^3 grid inside a sphere or a box, with exact axis-segment crossings.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <stdexcept>
#include <vector>

#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/mgpcg.h"

namespace cagebake::harmonic {
namespace {

using P3 = std::array<double, 3>;
constexpr int kStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

// An analytic domain in index space (sample (x, y, z) sits at the point (x, y, z)).
struct Domain {
  std::function<bool(const P3&)> inside;
  // Fraction t in (0, 1] along direction d from an inside point to the boundary.
  std::function<double(const P3&, int)> crossing;
};

Domain sphere(const P3& c, double radius) {
  Domain d;
  d.inside = [=](const P3& p) {
    const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    return dx * dx + dy * dy + dz * dz < radius * radius;
  };
  d.crossing = [=](const P3& p, int dir) {
    const int a = dir / 2;
    const double s = (dir & 1) ? 1.0 : -1.0;
    double dd = 0.0;
    for (int k = 0; k < 3; ++k) dd += (p[k] - c[k]) * (p[k] - c[k]);
    const double de = s * (p[a] - c[a]);
    return -de + std::sqrt(de * de - (dd - radius * radius));
  };
  return d;
}

Domain box(const P3& lo, const P3& hi) {
  Domain d;
  d.inside = [=](const P3& p) {
    for (int k = 0; k < 3; ++k)
      if (!(p[k] > lo[k] && p[k] < hi[k])) return false;
    return true;
  };
  d.crossing = [=](const P3& p, int dir) {
    const int a = dir / 2;
    return (dir & 1) ? hi[a] - p[a] : p[a] - lo[a];
  };
  return d;
}

// Boundary data: values at a point, one per lane.
using Data = std::function<void(const P3&, double*)>;

struct Problem {
  LaplaceSystemInput input;
  BoundaryValues values;
  std::vector<P3> rowPoint;  // crossing point of each value row
};

Problem makeProblem(int n, const Domain& dom, int lanes, const Data& data) {
  Problem pb;
  LaplaceSystemInput& in = pb.input;
  in.nx = in.ny = in.nz = n;
  in.classes.assign(std::size_t(n) * n * n, SampleClass::Outside);
  auto flat = [&](int x, int y, int z) { return std::int64_t(x) + std::int64_t(n) * (y + std::int64_t(n) * z); };
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if (dom.inside({double(x), double(y), double(z)})) in.classes[flat(x, y, z)] = SampleClass::Unknown;
  pb.values.columns = lanes;
  std::vector<std::int32_t> cols(static_cast<std::size_t>(lanes));
  for (int l = 0; l < lanes; ++l) cols[l] = l;
  std::vector<double> g(static_cast<std::size_t>(lanes));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        if (in.classes[flat(x, y, z)] != SampleClass::Unknown) continue;
        const P3 p{double(x), double(y), double(z)};
        for (int d = 0; d < 6; ++d) {
          const int X = x + kStep[d][0], Y = y + kStep[d][1], Z = z + kStep[d][2];
          const bool out = X < 0 || Y < 0 || Z < 0 || X >= n || Y >= n || Z >= n ||
                           in.classes[flat(X, Y, Z)] != SampleClass::Unknown;
          if (!out) continue;
          const double t = std::min(1.0, dom.crossing(p, d));
          const P3 q{p[0] + t * kStep[d][0], p[1] + t * kStep[d][1], p[2] + t * kStep[d][2]};
          data(q, g.data());
          const std::int32_t row = pb.values.addRow(cols.data(), g.data(), lanes);
          pb.rowPoint.push_back(q);
          in.cuts.push_back({flat(x, y, z), d, t, row});
        }
      }
  return pb;
}

// 8 linear functions f_k(p) = a_k + b_k . p.
constexpr int kLinearLanes = 8;
const double kLinA[kLinearLanes] = {1.0, 0.0, 0.0, 0.0, 2.0, -1.0, 0.5, 3.0};
const double kLinB[kLinearLanes][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1},
                                       {0.5, -0.3, 0.2}, {-0.1, 0.7, 0.4}, {0.9, 0.9, -0.9}, {-1, -2, 0.25}};
void linearData(const P3& p, double* g) {
  for (int k = 0; k < kLinearLanes; ++k) g[k] = kLinA[k] + kLinB[k][0] * p[0] + kLinB[k][1] * p[1] + kLinB[k][2] * p[2];
}

// 8 trilinear hat functions of the box [0, n-1]^3: non-negative, summing to 1 everywhere.
Data hatData(int n) {
  return [n](const P3& p, double* g) {
    double u[3];
    for (int k = 0; k < 3; ++k) u[k] = std::clamp(p[k] / double(n - 1), 0.0, 1.0);
    for (int c = 0; c < 8; ++c) {
      double w = 1.0;
      for (int k = 0; k < 3; ++k) w *= (c >> k & 1) ? u[k] : 1.0 - u[k];
      g[c] = w;
    }
  };
}

Domain testSphere(int n) {
  // Off-centre so no symmetry of the grid helps.
  return sphere({0.5 * (n - 1) + 0.137, 0.5 * (n - 1) - 0.211, 0.5 * (n - 1) + 0.073}, 0.41 * n);
}

struct Solved {
  LaplaceSystem sys;
  std::vector<double> b, x;
  SolveReport report;
  double seconds = 0.0;
  int levels = 0;
};

Solved solveProblem(const Problem& pb, int lanes, const MgpcgOptions& opt = {}) {
  Solved s;
  const auto t0 = std::chrono::steady_clock::now();
  s.sys = buildLaplaceSystem(pb.input);
  s.b.resize(std::size_t(s.sys.unknownCount) * lanes);
  s.x.resize(s.b.size());
  s.sys.assembleRhs(pb.values, 0, lanes, s.b.data());
  Mgpcg solver(s.sys, opt);
  s.levels = solver.levelCount();
  s.report = solver.solve(s.b.data(), s.x.data(), lanes);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

// Largest |tinyTheta * grad f| over the lanes (the error the tiny-theta rule may introduce).
double tinyThetaBound(double tinyTheta) {
  double m = 0.0;
  for (int k = 0; k < kLinearLanes; ++k)
    m = std::max(m, tinyTheta * (std::abs(kLinB[k][0]) + std::abs(kLinB[k][1]) + std::abs(kLinB[k][2])));
  return m;
}

void expectLinearReproduced(const Problem& pb, const Solved& s, double tol, const char* what) {
  ASSERT_TRUE(s.report.allConverged()) << what;
  double maxF = 0.0;
  for (std::int32_t i = 0; i < s.sys.unknownCount; ++i) {
    std::int32_t x, y, z;
    s.sys.coordinates(i, x, y, z);
    double f[kLinearLanes];
    linearData({double(x), double(y), double(z)}, f);
    for (int k = 0; k < kLinearLanes; ++k) maxF = std::max(maxF, std::abs(f[k]));
  }
  // Promoted samples carry g at the crossing, at most tinyTheta away: error <= tinyTheta |grad f|
  // there, and by the maximum principle everywhere.
  const double bound = 10.0 * tol * maxF + (s.sys.promotedSamples.empty() ? 0.0 : tinyThetaBound(pb.input.tinyTheta));
  double worst = 0.0;
  for (std::int32_t i = 0; i < s.sys.unknownCount; ++i) {
    std::int32_t x, y, z;
    s.sys.coordinates(i, x, y, z);
    double f[kLinearLanes];
    linearData({double(x), double(y), double(z)}, f);
    for (int k = 0; k < kLinearLanes; ++k) worst = std::max(worst, std::abs(s.x[std::size_t(i) * kLinearLanes + k] - f[k]));
  }
  EXPECT_LE(worst, bound) << what;
  std::printf("[ harmonic ] %s: unknowns %d, promoted %zu, levels %d, max |u - f| = %.3g (bound %.3g, max|f| %.3g)\n", what,
              s.sys.unknownCount, s.sys.promotedSamples.size(), s.levels, worst, bound, maxF);
}

TEST(HarmonicSolver, LinearFunctionsReproducedOnSphereAndIterationsFlat) {
  // (a) with the default tiny-theta rule (the bound then adds tinyTheta |grad f|) and with the
  // rule effectively off (1e-9: the pure 10 tol max|f| bound); (d) iteration counts.
  const MgpcgOptions opt;
  for (double tiny : {1e-3, 1e-9}) {
    std::vector<int> iters;
    for (int n : {16, 32, 64}) {
      Problem pb = makeProblem(n, testSphere(n), kLinearLanes, linearData);
      pb.input.tinyTheta = tiny;
      const Solved s = solveProblem(pb, kLinearLanes, opt);
      char what[64];
      std::snprintf(what, sizeof what, "sphere n=%d tinyTheta=%g", n, tiny);
      expectLinearReproduced(pb, s, opt.tolerance, what);
      int maxIt = 0;
      for (const auto& l : s.report.lanes) maxIt = std::max(maxIt, l.iterations);
      iters.push_back(maxIt);
      std::printf("[ harmonic ] %s: iterations per lane", what);
      for (const auto& l : s.report.lanes) std::printf(" %d", l.iterations);
      std::printf("; max residual %.2g; %.3f s (build + solve, 8 lanes)\n",
                  std::max_element(s.report.lanes.begin(), s.report.lanes.end(),
                                   [](const LaneReport& a, const LaneReport& b) { return a.residual < b.residual; })
                      ->residual,
                  s.seconds);
    }
    // (d) roughly flat under refinement.
    EXPECT_LE(iters.back(), 2 * iters.front() + 2);
    EXPECT_LE(iters.back(), 40);
  }
}

TEST(HarmonicSolver, LinearFunctionsReproducedInBox) {
  const int n = 24;
  const Problem pb = makeProblem(n, box({1.3, 0.6, 2.05}, {n - 2.4, n - 1.2, n - 3.7}), kLinearLanes, linearData);
  const Solved s = solveProblem(pb, kLinearLanes);
  expectLinearReproduced(pb, s, MgpcgOptions{}.tolerance, "box n=24");
}

TEST(HarmonicSolver, MatrixIsSymmetricMMatrix) {
  const int n = 32;
  const Problem pb = makeProblem(n, testSphere(n), kLinearLanes, linearData);
  const LaplaceSystem sys = buildLaplaceSystem(pb.input);
  ASSERT_GT(sys.unknownCount, 1000);
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
    int coupled = 0;
    for (int d = 0; d < 6; ++d) {
      const std::int32_t j = sys.neighbours[6 * std::size_t(i) + d];
      if (j < 0) continue;
      ++coupled;
      ASSERT_EQ(sys.neighbours[6 * std::size_t(j) + (d ^ 1)], i) << "A_ij != A_ji at " << i << ", " << j;
    }
    // Diagonal dominance: A_ii >= sum |A_ij|, strictly where a boundary term exists.
    ASSERT_GE(sys.diagonal[i], coupled);
    if (sys.termStart[i + 1] > sys.termStart[i]) {
      ASSERT_GT(sys.diagonal[i], coupled);
    }
  }
}

TEST(HarmonicSolver, PreconditionerIsSymmetricPositiveDefinite) {
  const int n = 40;
  const Problem pb = makeProblem(n, testSphere(n), 8, hatData(n));
  const LaplaceSystem sys = buildLaplaceSystem(pb.input);
  // The default (Gauss-Seidel, no boundary sweeps), Gauss-Seidel with boundary sweeps, Jacobi.
  for (const auto& [smoother, boundarySweeps] :
       {std::pair{Smoother::RedBlackGaussSeidel, 0}, std::pair{Smoother::RedBlackGaussSeidel, 2}, std::pair{Smoother::Jacobi, 2}}) {
  MgpcgOptions options;
  options.smoother = smoother;
  options.boundarySweeps = boundarySweeps;
  Mgpcg solver(sys, options);
  ASSERT_GE(solver.levelCount(), 3);
  const int lanes = 4;
  auto ws = solver.makeWorkspace(lanes);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const std::size_t m = std::size_t(sys.unknownCount) * lanes;
  std::vector<double> u(m), v(m), Mu(m), Mv(m);
  for (auto& a : u) a = U(rng);
  for (auto& a : v) a = U(rng);
  solver.applyPreconditioner(u.data(), Mu.data(), *ws);
  solver.applyPreconditioner(v.data(), Mv.data(), *ws);
  for (int l = 0; l < lanes; ++l) {
    double vMu = 0, uMv = 0, uMu = 0, scale = 0;
    for (std::int32_t i = 0; i < sys.unknownCount; ++i) {
      const std::size_t o = std::size_t(i) * lanes + l;
      vMu += v[o] * Mu[o];
      uMv += u[o] * Mv[o];
      uMu += u[o] * Mu[o];
      scale += std::abs(v[o] * Mu[o]);
    }
    // The V-cycle runs in single precision, so it is symmetric to float rounding: 2^-24 = 6e-8
    // per operation relative to the terms of the sum (measured up to 2.1e-9 of the scale here).
    EXPECT_LE(std::abs(vMu - uMv), 2e-7 * scale) << "lane " << l << ", smoother " << int(smoother);
    EXPECT_GT(uMu, 0.0) << "lane " << l;
    std::printf("[ harmonic ] smoother %d + %d boundary sweeps: |v.Mu - u.Mv| = %.1e of sum |v_i (Mu)_i|\n", int(smoother),
                boundarySweeps, std::abs(vMu - uMv) / scale);
  }
  }
}

TEST(HarmonicSolver, HatDataGivesPartitionOfUnityInUnitInterval) {
  // At tol 1e-8 the bars hold: |sum u - 1| <= 1e-6, u >= -1e-7 (at tol 1e-6 the sum
  // error is ~1e-5: the error is ||A^-1|| times the residual; see docs/harmonic.md).
  const int n = 32;
  const Problem pb = makeProblem(n, testSphere(n), 8, hatData(n));
  MgpcgOptions opt;
  opt.tolerance = 1e-8;
  const Solved s = solveProblem(pb, 8, opt);
  ASSERT_TRUE(s.report.allConverged());
  double worstSum = 0.0, minU = 1.0, maxU = 0.0;
  for (std::int32_t i = 0; i < s.sys.unknownCount; ++i) {
    double sum = 0.0;
    for (int k = 0; k < 8; ++k) {
      const double u = s.x[std::size_t(i) * 8 + k];
      sum += u;
      minU = std::min(minU, u);
      maxU = std::max(maxU, u);
    }
    worstSum = std::max(worstSum, std::abs(sum - 1.0));
  }
  EXPECT_LE(worstSum, 1e-6);
  EXPECT_GE(minU, -1e-7);
  EXPECT_LE(maxU, 1.0 + 1e-7);
  std::printf("[ harmonic ] hat data n=32: |sum - 1| <= %.2g, u in [%.3g, %.3g]\n", worstSum, minU, maxU);

  // The right-hand side of a block of columns equals those columns of the full one.
  std::vector<double> part(std::size_t(s.sys.unknownCount) * 3);
  s.sys.assembleRhs(pb.values, 5, 3, part.data());
  for (std::int32_t i = 0; i < s.sys.unknownCount; ++i)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(part[std::size_t(i) * 3 + k], s.b[std::size_t(i) * 8 + 5 + k]);
}

TEST(HarmonicSolver, BitwiseIdenticalForAnyThreadCount) {
  const int n = 40;
  const Problem pb = makeProblem(n, testSphere(n), 8, hatData(n));
  std::vector<double> x1, x2;
  SolveReport r1, r2;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    Solved s = solveProblem(pb, 8);
    x1 = s.x;
    r1 = s.report;
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    Solved s = solveProblem(pb, 8);
    x2 = s.x;
    r2 = s.report;
  }
  ASSERT_GT(x1.size(), 8u * 2 * Mgpcg::kReductionChunk);  // several reduction chunks
  ASSERT_EQ(x1.size(), x2.size());
  EXPECT_EQ(std::memcmp(x1.data(), x2.data(), x1.size() * sizeof(double)), 0);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(r1.lanes[k].iterations, r2.lanes[k].iterations);
    EXPECT_EQ(r1.lanes[k].residual, r2.lanes[k].residual);
  }
}

// Each lane's arithmetic is its own, in every kernel width (the compiled vector widths 1, 4, 8,
// 16, 32, 64, and the widths zero-padded up to them): 8 hat lanes solved as one block, one at a
// time, as 5 + 3 (padded to 8 and 4) and inside 20 and 40 columns (padded to 32 and 64) give the
// same bits, iterations and residuals; so does the preconditioner with a padded workspace.
TEST(HarmonicSolver, EveryLaneWidthGivesTheSameBits) {
  const int n = 20, lanes = 8;
  const Problem pb = makeProblem(n, testSphere(n), lanes, hatData(n));
  const LaplaceSystem sys = buildLaplaceSystem(pb.input);
  const std::size_t U = std::size_t(sys.unknownCount);
  std::vector<double> b(U * lanes), x(U * lanes);
  sys.assembleRhs(pb.values, 0, lanes, b.data());
  Mgpcg solver(sys);
  const SolveReport reference = solver.solve(b.data(), x.data(), lanes);
  ASSERT_TRUE(reference.allConverged());
  // Columns [first, first + count) of b solved inside a block of `width` columns (zeros after).
  auto solveColumns = [&](int first, int count, int width, std::vector<double>& out, std::vector<LaneReport>& reports) {
    std::vector<double> bw(U * width, 0.0), xw(U * width, 0.0);
    for (std::size_t i = 0; i < U; ++i)
      for (int l = 0; l < count; ++l) bw[i * width + l] = b[i * lanes + first + l];
    const SolveReport r = solver.solve(bw.data(), xw.data(), width);
    for (std::size_t i = 0; i < U; ++i)
      for (int l = 0; l < count; ++l) out[i * lanes + first + l] = xw[i * width + l];
    for (int l = 0; l < count; ++l) reports[std::size_t(first + l)] = r.lanes[std::size_t(l)];
    for (int l = count; l < width; ++l) EXPECT_EQ(r.lanes[std::size_t(l)].iterations, 0) << "zero lane " << l << " of " << width;
  };
  const std::vector<std::vector<std::pair<int, int>>> plans = {
      {{0, 1}, {1, 1}, {2, 1}, {3, 1}, {4, 1}, {5, 1}, {6, 1}, {7, 1}},  // width 1
      {{0, 4}, {4, 4}},                                                   // 4
      {{0, 5}, {5, 3}},                                                   // 5 -> 8, 3 -> 4
      {{0, 8}}};
  for (const auto& plan : plans)
    for (int extra : {0, 12, 32}) {  // the last block also padded with zero columns: 20 -> 32, 40 -> 64
      std::vector<double> out(U * lanes, -1.0);
      std::vector<LaneReport> reports(lanes);
      for (const auto& [first, count] : plan) solveColumns(first, count, count + (first + count == lanes ? extra : 0), out, reports);
      EXPECT_EQ(0, std::memcmp(out.data(), x.data(), out.size() * sizeof(double))) << plan.size() << " blocks, " << extra << " extra";
      for (int l = 0; l < lanes; ++l) {
        EXPECT_EQ(reports[std::size_t(l)].iterations, reference.lanes[std::size_t(l)].iterations) << l;
        EXPECT_EQ(reports[std::size_t(l)].residual, reference.lanes[std::size_t(l)].residual) << l;
      }
    }
  // The preconditioner through a workspace of 5 (padded to 8) equals the first 5 lanes of 8.
  auto ws5 = solver.makeWorkspace(5);
  auto ws8 = solver.makeWorkspace(8);
  std::vector<double> r5(U * 5), z5(U * 5), z8(U * 8);
  for (std::size_t i = 0; i < U; ++i)
    for (int l = 0; l < 5; ++l) r5[i * 5 + l] = b[i * lanes + l];
  std::vector<double> r8(U * 8, 0.0);
  for (std::size_t i = 0; i < U; ++i)
    for (int l = 0; l < 5; ++l) r8[i * 8 + l] = r5[i * 5 + l];
  solver.applyPreconditioner(r5.data(), z5.data(), *ws5);
  solver.applyPreconditioner(r8.data(), z8.data(), *ws8);
  for (std::size_t i = 0; i < U; ++i)
    for (int l = 0; l < 5; ++l) ASSERT_EQ(z5[i * 5 + l], z8[i * 8 + l]) << i << " " << l;
  EXPECT_EQ(Mgpcg::paddedWidth(5), 8);
  EXPECT_EQ(Mgpcg::paddedWidth(40), 64);
  EXPECT_EQ(Mgpcg::kernelWidthAtMost(12), 8);
  EXPECT_EQ(Mgpcg::kernelWidthAtMost(3), 1);
}

TEST(HarmonicSolver, TinyThetaMakesTheSampleDirichlet) {
  const int n = 9;
  Problem pb = makeProblem(n, box({1.5, 1.5, 1.5}, {7.5, 7.5, 7.5}), kLinearLanes, linearData);
  // Move the -x crossing of sample (2, 4, 4) to theta = 1e-5.
  const std::int64_t s = 2 + 9 * (4 + 9 * 4);
  bool moved = false;
  for (Cut& c : pb.input.cuts)
    if (c.sample == s && c.direction == 0) {
      c.theta = 1e-5;
      const P3 q{2.0 - 1e-5, 4.0, 4.0};
      double g[kLinearLanes];
      linearData(q, g);
      std::int32_t cols[kLinearLanes];
      for (int k = 0; k < kLinearLanes; ++k) cols[k] = k;
      c.valueRow = pb.values.addRow(cols, g, kLinearLanes);
      moved = true;
    }
  ASSERT_TRUE(moved);
  const Solved sv = solveProblem(pb, kLinearLanes);
  const LaplaceSystem& sys = sv.sys;
  EXPECT_EQ(sys.classes[s], SampleClass::Dirichlet);
  EXPECT_EQ(sys.unknownOfSample[s], -1);
  ASSERT_EQ(sys.promotedSamples.size(), 1u);
  EXPECT_EQ(sys.promotedSamples[0], s);
  // Its +x neighbour (3, 4, 4) sees it as a known value: weight-1 term, no coupling.
  const std::int32_t j = sys.unknownOfSample[s + 1];
  ASSERT_GE(j, 0);
  EXPECT_EQ(sys.neighbours[6 * std::size_t(j) + 0], -1);
  EXPECT_EQ(sys.diagonal[j], 6.0);
  bool hasTerm = false;
  for (std::int64_t t = sys.termStart[j]; t < sys.termStart[j + 1]; ++t) hasTerm |= sys.termWeight[t] == 1.0;
  EXPECT_TRUE(hasTerm);
  for (std::int32_t i = 0; i < sys.unknownCount; ++i)
    for (int d = 0; d < 6; ++d) {
      const std::int32_t k = sys.neighbours[6 * std::size_t(i) + d];
      if (k >= 0) {
        ASSERT_EQ(sys.neighbours[6 * std::size_t(k) + (d ^ 1)], i);
      }
    }
  expectLinearReproduced(pb, sv, MgpcgOptions{}.tolerance, "box n=9 with a promoted sample");
}

// SolveControl: a looser scale stops earlier, within the scaled target; a starting guess is
// used (the exact solution takes no iteration, a slightly perturbed one fewer than from zero)
// and the result meets the unscaled target. The bake's refined blocks rely on both.
TEST(HarmonicSolver, SolveControlScalesTheTargetAndStartsFromAGuess) {
  const int n = 32, lanes = 8;
  const Problem pb = makeProblem(n, testSphere(n), lanes, hatData(n));
  MgpcgOptions opt;
  opt.tolerance = 1e-9;
  const Solved s = solveProblem(pb, lanes, opt);
  ASSERT_TRUE(s.report.allConverged());
  const Mgpcg solver(s.sys, opt);

  std::vector<double> x(s.x.size());
  SolveControl loose;
  loose.toleranceScale = 1e3;
  const SolveReport early = solver.solve(s.b.data(), x.data(), lanes, loose);
  EXPECT_TRUE(early.allConverged());
  EXPECT_LT(early.iterations, s.report.iterations);
  for (const LaneReport& l : early.lanes) EXPECT_LE(l.residual, 1e-6);

  SolveControl warm;
  warm.initialGuess = true;
  x = s.x;
  const SolveReport exact = solver.solve(s.b.data(), x.data(), lanes, warm);
  EXPECT_EQ(exact.iterations, 0);
  EXPECT_TRUE(exact.allConverged());
  EXPECT_EQ(x, s.x);  // left as it was

  std::vector<double> guess = s.x;
  for (std::size_t e = 0; e < guess.size(); ++e) guess[e] += 1e-4 * std::sin(0.37 * double(e));
  x = guess;
  const SolveReport fromGuess = solver.solve(s.b.data(), x.data(), lanes, warm);
  EXPECT_TRUE(fromGuess.allConverged());
  EXPECT_LT(fromGuess.iterations, s.report.iterations);
  for (const LaneReport& l : fromGuess.lanes) EXPECT_LE(l.residual, 1e-9);
  double change = 0.0;
  for (std::size_t e = 0; e < x.size(); ++e) change = std::max(change, std::fabs(x[e] - guess[e]));
  EXPECT_GT(change, 1e-5);  // it did move from the perturbed guess
  std::printf("[ harmonic ] n=%d: %d iterations from 0, %d at scale 1e3, %d from a 1e-4 perturbation of the solution\n", n,
              s.report.iterations, early.iterations, fromGuess.iterations);
}

TEST(HarmonicSolver, IterationCapReportsNotConverged) {
  const int n = 32;
  const Problem pb = makeProblem(n, testSphere(n), 8, hatData(n));
  MgpcgOptions opt;
  opt.maxIterations = 2;
  const Solved s = solveProblem(pb, 8, opt);
  EXPECT_FALSE(s.report.allConverged());
  for (const auto& l : s.report.lanes) {
    EXPECT_FALSE(l.converged);
    EXPECT_FALSE(l.breakdown);
    EXPECT_EQ(l.iterations, 2);
    EXPECT_TRUE(std::isfinite(l.residual));
    EXPECT_GT(l.residual, opt.tolerance);
    EXPECT_LT(l.residual, 1.0);
  }
}

TEST(HarmonicSolver, ZeroRightHandSideAndTinySystem) {
  // A box with 2x2x2 unknowns: solved on the coarsest (dense) level directly.
  const int n = 4;
  const Problem pb = makeProblem(n, box({0.5, 0.5, 0.5}, {2.5, 2.5, 2.5}), kLinearLanes, linearData);
  const Solved s = solveProblem(pb, kLinearLanes);
  EXPECT_EQ(s.sys.unknownCount, 8);
  EXPECT_EQ(s.levels, 1);
  expectLinearReproduced(pb, s, MgpcgOptions{}.tolerance, "box 2^3");
  // Lane 1 of a zero b: x = 0, 0 iterations, converged.
  Mgpcg solver(s.sys);
  std::vector<double> b(s.b.size(), 0.0), x(s.b.size(), 1.0);
  const SolveReport r = solver.solve(b.data(), x.data(), kLinearLanes);
  EXPECT_TRUE(r.allConverged());
  EXPECT_EQ(r.lanes[1].iterations, 0);
  EXPECT_EQ(x[1], 0.0);
}

TEST(HarmonicSolver, InconsistentInputIsRejected) {
  const int n = 8;
  Problem pb = makeProblem(n, box({1.5, 1.5, 1.5}, {5.5, 5.5, 5.5}), 1, [](const P3&, double* g) { g[0] = 1.0; });
  LaplaceSystemInput missing = pb.input;
  missing.cuts.pop_back();
  EXPECT_THROW(buildLaplaceSystem(missing), std::invalid_argument);
  LaplaceSystemInput badTheta = pb.input;
  badTheta.cuts[0].theta = 1.5;
  EXPECT_THROW(buildLaplaceSystem(badTheta), std::invalid_argument);
  LaplaceSystemInput oneSided = pb.input;
  const std::int64_t s = 3 + 8 * (3 + 8 * 3);  // interior sample, +x neighbour interior too
  oneSided.cuts.push_back({s, 1, 0.5, 0});
  EXPECT_THROW(buildLaplaceSystem(oneSided), std::invalid_argument);
  LaplaceSystemInput noValue = pb.input;
  noValue.classes[s] = SampleClass::Dirichlet;
  EXPECT_THROW(buildLaplaceSystem(noValue), std::invalid_argument);
  noValue.dirichlet.push_back({s, 0});
  EXPECT_NO_THROW(buildLaplaceSystem(noValue));
  // Smoother weights outside their convergent ranges.
  const LaplaceSystem sys = buildLaplaceSystem(pb.input);
  for (const double w : {0.0, 2.0, -1.0}) {
    MgpcgOptions o;
    o.sorOmega = w;
    EXPECT_THROW(Mgpcg(sys, o), std::invalid_argument) << "sorOmega " << w;
  }
  MgpcgOptions jacobi;
  jacobi.omega = 1.0;
  EXPECT_THROW(Mgpcg(sys, jacobi), std::invalid_argument);
  // A Gauss-Seidel workspace has no Jacobi buffers: a Jacobi solver refuses it.
  jacobi.omega = 2.0 / 3.0;
  jacobi.smoother = Smoother::Jacobi;
  jacobi.maxCoarsestUnknowns = 1;  // keep a V-cycle even on this small system
  const Mgpcg gaussSeidelSolver(sys, MgpcgOptions{}), jacobiSolver(sys, jacobi);
  ASSERT_GT(jacobiSolver.levelCount(), 1);
  auto ws = gaussSeidelSolver.makeWorkspace(1);
  std::vector<double> rhs(std::size_t(sys.unknownCount), 1.0), sol(rhs.size());
  EXPECT_THROW(jacobiSolver.solve(rhs.data(), sol.data(), *ws), std::invalid_argument);
  EXPECT_NO_THROW(gaussSeidelSolver.solve(rhs.data(), sol.data(), *ws));
}

}  // namespace
}  // namespace cagebake::harmonic

namespace cagebake::harmonic {
namespace {
// Timing at a larger size (not part of the suite: --gtest_also_run_disabled_tests).
TEST(HarmonicSolver, DISABLED_TimingSphere128) {
  for (int n : {96, 128})
  for (const Smoother smoother : {Smoother::RedBlackGaussSeidel, Smoother::Jacobi}) {
    MgpcgOptions opt;
    opt.smoother = smoother;
    if (smoother == Smoother::Jacobi) opt.boundarySweeps = 2;  // its best setting
    const Problem pb = makeProblem(n, testSphere(n), 8, hatData(n));
    const auto t0 = std::chrono::steady_clock::now();
    const LaplaceSystem sys = buildLaplaceSystem(pb.input);
    std::vector<double> b(std::size_t(sys.unknownCount) * 8), x(b.size());
    sys.assembleRhs(pb.values, 0, 8, b.data());
    const auto t1 = std::chrono::steady_clock::now();
    Mgpcg solver(sys, opt);
    const auto t2 = std::chrono::steady_clock::now();
    const SolveReport r = solver.solve(b.data(), x.data(), 8);
    const auto t3 = std::chrono::steady_clock::now();
    auto sec = [](auto a, auto c) { return std::chrono::duration<double>(c - a).count(); };
    std::printf("[ harmonic ] %s, sweeps %d+%d n=%d unknowns %d levels %d iterations %d: system %.3f s, hierarchy %.3f s, solve %.3f s "
                "(8 lanes), hierarchy %.1f MB, workspace %.1f MB, estimate %.1f MB\n",
                smoother == Smoother::Jacobi ? "Jacobi" : "Gauss-Seidel", opt.fullSweeps, opt.boundarySweeps, n, sys.unknownCount, solver.levelCount(), r.iterations, sec(t0, t1), sec(t1, t2), sec(t2, t3),
                solver.hierarchyBytes() / 1e6, solver.workspaceBytes(8) / 1e6,
                Mgpcg::estimateBytes(sys.unknownCount, 8) / 1e6);
    EXPECT_TRUE(r.allConverged());
  }
}
}  // namespace
}  // namespace cagebake::harmonic
