// The composite MGPCG over CSR (bake/src/composite_mgpcg.h) on Poisson test hierarchies
// (composite_poisson.h): Galerkin operators, the V-cycle's symmetry, flat iterations, agreement
// with Eigen's direct solve, lanes and threads.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "composite_mgpcg.h"
#include "csr_level.h"
#include "composite_poisson.h"
#include "galerkin_product.h"

namespace cagebake::harmonic {
namespace {

using testing::ballPoisson;
using testing::boxPoisson;
using testing::CoarseRule;
using testing::lShapePoisson;
using testing::PoissonProblem;

Eigen::SparseMatrix<double> toEigen(const CsrMatrix& m) {
  std::vector<Eigen::Triplet<double>> t;
  for (std::int32_t r = 0; r < m.rows; ++r)
    for (std::int64_t e = m.rowStart[r]; e < m.rowStart[r + 1]; ++e) t.emplace_back(r, m.column[e], m.value[e]);
  Eigen::SparseMatrix<double> s(m.rows, m.cols);
  s.setFromTriplets(t.begin(), t.end());
  return s;
}

// Right-hand sides, n x lanes row-major: random in [-1, 1] (every frequency), all ones, a point
// source, and data on one face (what Dirichlet values 1 on x = 0 give), repeating.
std::vector<double> rightHandSides(const PoissonProblem& pb, int lanes, unsigned seed = 3) {
  const std::size_t n = pb.node.size();
  std::vector<double> b(n * std::size_t(lanes), 0.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int l = 0; l < lanes; ++l)
    for (std::size_t i = 0; i < n; ++i) {
      double v = 0.0;
      switch (l % 4) {
        case 0: v = U(rng); break;
        case 1: v = 1.0; break;
        case 2: v = i == n / 2 ? 1.0 : 0.0; break;
        case 3: v = pb.node[i][0] == 1 ? 1.0 : 0.0; break;
      }
      b[i * std::size_t(lanes) + std::size_t(l)] = v;
    }
  return b;
}

CompositeMgpcgOptions tight(double tol = 1e-9) {
  CompositeMgpcgOptions o;
  o.tolerance = tol;
  return o;
}

TEST(CompositeMgpcg, GalerkinOperatorsAreSymmetricDefiniteAndMatchEigensProduct) {
  for (const PoissonProblem& pb : {boxPoisson(15), lShapePoisson(15)}) {
    CsrMatrix A = pb.hierarchy.matrix;
    for (std::size_t k = 0; k < pb.hierarchy.prolongation.size(); ++k) {
      const CsrMatrix& P = pb.hierarchy.prolongation[k];
      const CsrMatrix C = galerkinProduct(A, P, transposeCsr(P));
      checkCsr(C, "Galerkin product");
      const Eigen::SparseMatrix<double> Pe = toEigen(P), Ae = toEigen(A);
      const Eigen::MatrixXd ref = Eigen::MatrixXd(Pe.transpose() * Ae * Pe);
      const Eigen::MatrixXd got = Eigen::MatrixXd(toEigen(C));
      // The same sums in another order: equal to a few ulps of the entries (<= 6 here).
      EXPECT_LE((got - ref).cwiseAbs().maxCoeff(), 1e-14 * ref.cwiseAbs().maxCoeff()) << "level " << k + 1;
      EXPECT_EQ((got - got.transpose()).cwiseAbs().maxCoeff(), 0.0) << "exactly symmetric, level " << k + 1;
      EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(got).info(), Eigen::Success) << "positive definite, level " << k + 1;
      A = C;
    }
  }
}

TEST(CompositeMgpcg, TransposeIsAnInvolutionAndMalformedMatricesAreRejected) {
  const PoissonProblem pb = lShapePoisson(7);
  const CsrMatrix& P = pb.hierarchy.prolongation[0];
  const CsrMatrix tt = transposeCsr(transposeCsr(P));
  EXPECT_EQ(tt.rowStart, P.rowStart);
  EXPECT_EQ(tt.column, P.column);
  EXPECT_EQ(tt.value, P.value);
  CsrMatrix bad = P;
  std::swap(bad.column[0], bad.column[1]);  // unsorted row
  EXPECT_THROW(checkCsr(bad, "P"), std::invalid_argument);
  bad = P;
  bad.column[0] = P.cols;
  EXPECT_THROW(checkCsr(bad, "P"), std::invalid_argument);
  bad = P;
  bad.rowStart.pop_back();
  EXPECT_THROW(checkCsr(bad, "P"), std::invalid_argument);

  CompositeHierarchy h = pb.hierarchy;
  h.prolongation[1].rows += 1;  // does not match level 1's unknowns
  EXPECT_THROW(CompositeMgpcg{h}, std::invalid_argument);
  h = pb.hierarchy;
  h.matrix.value[0] = -1.0;  // row 0's first entry is its diagonal (no -z, -y, -x neighbour)
  ASSERT_EQ(h.matrix.column[0], 0);
  EXPECT_THROW(CompositeMgpcg{h}, std::invalid_argument);
  CompositeMgpcg ok(pb.hierarchy);
  EXPECT_THROW(ok.makeWorkspace(17), std::invalid_argument);
  EXPECT_THROW(ok.makeWorkspace(0), std::invalid_argument);
  CompositeMgpcgOptions o;
  o.sorOmega = 2.0;
  EXPECT_THROW((CompositeMgpcg{pb.hierarchy, o}), std::invalid_argument);
}

TEST(CompositeMgpcg, VcycleIsSymmetricAndPositiveForEverySmoother) {
  for (const PoissonProblem& pb : {boxPoisson(31), lShapePoisson(31, CoarseRule::Coincident), lShapePoisson(31)}) {
  const std::int32_t n = pb.hierarchy.matrix.rows;
  for (const auto precision : {VcyclePrecision::Double, VcyclePrecision::Single})
    for (const auto smoother : {CompositeSmoother::Jacobi, CompositeSmoother::Chebyshev, CompositeSmoother::MulticolourGaussSeidel}) {
      CompositeMgpcgOptions o;
      o.smoother = smoother;
      o.precision = precision;
      const CompositeMgpcg solver(pb.hierarchy, o);
      ASSERT_GE(solver.levelCount(), 3);
      const int lanes = 4;
      auto ws = solver.makeWorkspace(lanes);
      std::mt19937 rng(11);
      std::uniform_real_distribution<double> U(-1.0, 1.0);
      std::vector<double> u(std::size_t(n) * lanes), v(u.size()), Mu(u.size()), Mv(u.size());
      for (auto& a : u) a = U(rng);
      for (auto& a : v) a = U(rng);
      solver.applyPreconditioner(u.data(), Mu.data(), *ws);
      solver.applyPreconditioner(v.data(), Mv.data(), *ws);
      for (int l = 0; l < lanes; ++l) {
        double vMu = 0, uMv = 0, uMu = 0, scale = 0;
        for (std::int32_t i = 0; i < n; ++i) {
          const std::size_t e = std::size_t(i) * lanes + l;
          vMu += v[e] * Mu[e];
          uMv += u[e] * Mv[e];
          uMu += u[e] * Mu[e];
          scale += std::abs(v[e] * Mu[e]);
        }
        // Rounding only: double ~1e-16 per operation, float 6e-8 (2^-24), relative to the terms.
        const double bound = precision == VcyclePrecision::Double ? 1e-12 : 2e-6;
        EXPECT_LE(std::abs(vMu - uMv), bound * scale) << "smoother " << int(smoother) << " precision " << int(precision);
        EXPECT_GT(uMu, 0.0);
        if (l == 0)
          std::printf("[ composite ] %d unknowns, smoother %d precision %d (0 single, 1 double): |v.Mu - u.Mv| = %.1e of sum |v_i (Mu)_i|\n", n, int(smoother), int(precision),
                      std::abs(vMu - uMv) / scale);
      }
    }
  }
}

// The whole V-cycle as a dense matrix (columns M^-1 e_j, 16 at a time) on small problems with
// every level used down to a handful of unknowns: its symmetric part's smallest eigenvalue is
// positive (definite on every mode, not only on random vectors) for every smoother.
TEST(CompositeMgpcg, VcycleMatrixIsPositiveDefiniteOnEveryMode) {
  for (const PoissonProblem& pb : {boxPoisson(7), lShapePoisson(7), ballPoisson(7)})
    for (const auto smoother : {CompositeSmoother::Jacobi, CompositeSmoother::Chebyshev, CompositeSmoother::MulticolourGaussSeidel})
      for (int sweeps : {1, 2}) {
        CompositeMgpcgOptions o;
        o.smoother = smoother;
        o.sweeps = sweeps;
        o.precision = VcyclePrecision::Double;
        o.maxCoarsestUnknowns = 8;
        const CompositeMgpcg solver(pb.hierarchy, o);
        ASSERT_GE(solver.levelCount(), 3);
        const std::int32_t n = pb.hierarchy.matrix.rows;
        const int lanes = 16;
        auto ws = solver.makeWorkspace(lanes);
        Eigen::MatrixXd M(n, n);
        std::vector<double> e(std::size_t(n) * lanes), z(e.size());
        for (std::int32_t j0 = 0; j0 < n; j0 += lanes) {
          std::fill(e.begin(), e.end(), 0.0);
          for (int l = 0; l < lanes && j0 + l < n; ++l) e[std::size_t(j0 + l) * lanes + l] = 1.0;
          solver.applyPreconditioner(e.data(), z.data(), *ws);
          for (int l = 0; l < lanes && j0 + l < n; ++l)
            for (std::int32_t i = 0; i < n; ++i) M(i, j0 + l) = z[std::size_t(i) * lanes + l];
        }
        const double asym = (M - M.transpose()).cwiseAbs().maxCoeff() / M.cwiseAbs().maxCoeff();
        const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (M + M.transpose())).eigenvalues();
        EXPECT_LE(asym, 1e-12) << "smoother " << int(smoother);
        EXPECT_GT(ev.minCoeff(), 0.0) << n << " unknowns, smoother " << int(smoother) << ", " << sweeps << " sweeps";
        std::printf("[ composite ] %d unknowns, %d levels, smoother %d x%d: eigenvalues of M^-1 in [%.2e, %.2e], asymmetry %.1e\n", n,
                    solver.levelCount(), int(smoother), sweeps, ev.minCoeff(), ev.maxCoeff(), asym);
      }
}

// Iterations to the 1e-9 residual for `lanes` lanes (the most over them; lane 0 is random data,
// the hardest: every frequency).
int iterationsFor(const PoissonProblem& pb, const CompositeMgpcgOptions& o, int lanes = 1, double* setup = nullptr) {
  const CompositeMgpcg solver(pb.hierarchy, o);
  const std::vector<double> b = rightHandSides(pb, lanes);
  std::vector<double> x(b.size());
  const SolveReport r = solver.solve(b.data(), x.data(), lanes);
  EXPECT_TRUE(r.allConverged());
  if (setup) *setup = solver.setupSeconds();
  return r.iterations;
}

// Iterations at 15^3, 31^3, 63^3 for the problem family: at most 2 more at 63^3 than at 15^3.
void expectFlat(const char* name, PoissonProblem (*make)(int, CoarseRule), CoarseRule rule, const CompositeMgpcgOptions& o, int lanes) {
  int first = 0;
  for (int n : {15, 31, 63}) {
    double setup = 0;
    const int it = iterationsFor(make(n, rule), o, lanes, &setup);
    std::printf("[ composite ] %s %d^3 (%s coarse nodes, smoother %d, %d lanes): %d iterations to 1e-9, setup %.2f s\n", name, n,
                rule == CoarseRule::Coincident ? "coincident" : "support", int(o.smoother), lanes, it, setup);
    if (n == 15) first = it;
    EXPECT_LE(it, first + 2) << name << " n = " << n;
    EXPECT_LE(it, 20) << name << " n = " << n;
  }
}

TEST(CompositeMgpcg, IterationsFlatUnderRefinementOnBoxes) {
  expectFlat("box", boxPoisson, CoarseRule::Coincident, tight(), 4);
  expectFlat("box", boxPoisson, CoarseRule::Support, tight(), 1);
}

TEST(CompositeMgpcg, IterationsFlatUnderRefinementOnAnLShape) {
  expectFlat("L-shape", lShapePoisson, CoarseRule::Support, tight(), 4);
}

TEST(CompositeMgpcg, IterationsFlatUnderRefinementForTheOtherSmoothers) {
  for (const auto smoother : {CompositeSmoother::Chebyshev, CompositeSmoother::Jacobi}) {
    CompositeMgpcgOptions o = tight();
    o.smoother = smoother;
    o.sweeps = smoother == CompositeSmoother::Chebyshev ? 3 : 2;
    expectFlat("box", boxPoisson, CoarseRule::Coincident, o, 1);
  }
}

TEST(CompositeMgpcg, SolutionMatchesEigensDirectSolve) {
  for (const PoissonProblem& pb : {ballPoisson(31), lShapePoisson(15)}) {
    const int lanes = 4;
    const std::size_t n = pb.node.size();
    const CompositeMgpcg solver(pb.hierarchy, tight(1e-10));
    const std::vector<double> b = rightHandSides(pb, lanes);
    std::vector<double> x(b.size());
    const SolveReport r = solver.solve(b.data(), x.data(), lanes);
    ASSERT_TRUE(r.allConverged());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(toEigen(pb.hierarchy.matrix));
    ASSERT_EQ(ldlt.info(), Eigen::Success);
    for (int l = 0; l < lanes; ++l) {
      Eigen::VectorXd bl(static_cast<Eigen::Index>(n)), xl(static_cast<Eigen::Index>(n));
      for (std::size_t i = 0; i < n; ++i) {
        bl[Eigen::Index(i)] = b[i * lanes + l];
        xl[Eigen::Index(i)] = x[i * lanes + l];
      }
      const Eigen::VectorXd ref = ldlt.solve(bl);
      // |x - x*| <= ||A^-1||_inf ||b - A x||_inf; ||A^-1||_inf is the max of A^-1 1, the solution
      // for b = 1 (A^-1 >= 0), <= 34 for these domains (<= 31 wide: 32^2 / 8 in 1D, less in 3D).
      const Eigen::VectorXd ones = ldlt.solve(Eigen::VectorXd::Ones(Eigen::Index(n)));
      const double bound = ones.maxCoeff() * r.lanes[std::size_t(l)].residualAbsolute;
      const double err = (xl - ref).cwiseAbs().maxCoeff();
      EXPECT_LE(err, bound * 1.0001 + 1e-14) << "lane " << l;
      EXPECT_LE(err, 1e-8 * ref.cwiseAbs().maxCoeff()) << "lane " << l;
    }
  }
}

TEST(CompositeMgpcg, LanesGiveBitwiseTheSingleLaneResults) {
  const PoissonProblem pb = lShapePoisson(31);
  const std::size_t n = pb.node.size();
  for (const auto smoother : {CompositeSmoother::MulticolourGaussSeidel, CompositeSmoother::Chebyshev}) {
    CompositeMgpcgOptions o = tight();
    o.smoother = smoother;
    const CompositeMgpcg solver(pb.hierarchy, o);
    const int widest = 16;
    const std::vector<double> all = rightHandSides(pb, widest, 5);
    // The single-lane solutions.
    std::vector<std::vector<double>> single(widest, std::vector<double>(n));
    std::vector<int> its(widest);
    for (int l = 0; l < widest; ++l) {
      std::vector<double> b(n);
      for (std::size_t i = 0; i < n; ++i) b[i] = all[i * widest + l];
      its[l] = solver.solve(b.data(), single[l].data(), 1).lanes[0].iterations;
    }
    for (int lanes : {3, 4, 8, 16}) {
      std::vector<double> b(n * lanes), x(n * lanes);
      for (std::size_t i = 0; i < n; ++i)
        for (int l = 0; l < lanes; ++l) b[i * lanes + l] = all[i * widest + l];
      const SolveReport r = solver.solve(b.data(), x.data(), lanes);
      for (int l = 0; l < lanes; ++l) {
        EXPECT_EQ(r.lanes[l].iterations, its[l]) << lanes << " lanes, lane " << l;
        bool same = true;
        for (std::size_t i = 0; i < n && same; ++i) same = std::memcmp(&x[i * lanes + l], &single[l][i], sizeof(double)) == 0;
        EXPECT_TRUE(same) << lanes << " lanes, lane " << l << ", smoother " << int(smoother);
      }
    }
  }
}

TEST(CompositeMgpcg, BitwiseIdenticalForOneAndTwoThreads) {
  for (const PoissonProblem& pb : {boxPoisson(31), lShapePoisson(31)}) {
    const int lanes = 8;
    const std::vector<double> b = rightHandSides(pb, lanes);
    std::vector<double> x1(b.size()), x2(b.size());
    SolveReport r1, r2;
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
      const CompositeMgpcg solver(pb.hierarchy, tight());
      r1 = solver.solve(b.data(), x1.data(), lanes);
    }
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
      const CompositeMgpcg solver(pb.hierarchy, tight());
      r2 = solver.solve(b.data(), x2.data(), lanes);
    }
    EXPECT_EQ(r1.iterations, r2.iterations);
    EXPECT_EQ(std::memcmp(x1.data(), x2.data(), x1.size() * sizeof(double)), 0);
    for (int l = 0; l < lanes; ++l) EXPECT_EQ(r1.lanes[l].residual, r2.lanes[l].residual);
  }
}

TEST(CompositeMgpcg, MemoryEstimateBoundsWhatIsAllocated) {
  for (const PoissonProblem& pb : {boxPoisson(31), lShapePoisson(31, CoarseRule::Support)})
    for (const auto precision : {VcyclePrecision::Single, VcyclePrecision::Double})
      for (int lanes : {1, 3, 8, 16}) {
        CompositeMgpcgOptions o;
        o.precision = precision;
        const CompositeMgpcg solver(pb.hierarchy, o);
        const std::size_t held = solver.hierarchyBytes() + solver.workspaceBytes(lanes);
        const std::size_t est = CompositeMgpcg::estimateBytes(pb.hierarchy, lanes, o);
        EXPECT_GE(est, held) << lanes << " lanes";
        // The estimate adds the setup's transient peak and assumes 27 entries per coarse row:
        // within 3x of what is held.
        EXPECT_LE(est, 3 * held) << lanes << " lanes";
        // lanes = 0: the levels held after setup alone (the bake's band phase).
        const std::size_t levels = CompositeMgpcg::estimateBytes(pb.hierarchy, 0, o);
        EXPECT_GE(levels, solver.hierarchyBytes());
        EXPECT_LE(levels, 3 * solver.hierarchyBytes());
        if (lanes == 8)
          std::printf("[ composite ] %d unknowns, 8 lanes, precision %d: held %.1f MB, estimate %.1f MB\n", pb.hierarchy.matrix.rows,
                      int(precision), held / 1e6, est / 1e6);
      }
}

// borrowRounded (level 0's A and the P_k in the float V-cycle) rounds each double as it reads it:
// its products must be the rounded copy's bit for bit, with no value array of its own.
TEST(CompositeMgpcg, BorrowedRoundedValuesGiveTheRoundedCopysProducts) {
  const PoissonProblem pb = ballPoisson(15);
  // A non-dyadic scaling, so that rounding to float matters.
  CsrMatrix A = pb.hierarchy.matrix;
  for (double& v : A.value) v *= 1.0 / 3.0;
  for (const CsrMatrix* M : {static_cast<const CsrMatrix*>(&A), &pb.hierarchy.prolongation[0]}) {
    composite::CsrView<float> copy, borrowed;
    copy.assign(*M, true);
    composite::borrowRounded(borrowed, *M);
    EXPECT_TRUE(borrowed.ownValue.empty());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<float> x(std::size_t(M->cols) * 4);
    for (float& v : x) v = u(rng);
    std::vector<float> y1(std::size_t(M->rows) * 4), y2(y1.size());
    composite::csrMultiply<4>(copy, x.data(), y1.data());
    composite::csrMultiply<4>(borrowed, x.data(), y2.data());
    EXPECT_EQ(std::memcmp(y1.data(), y2.data(), y1.size() * sizeof(float)), 0);
  }
}

TEST(CompositeMgpcg, ZeroRightHandSideTinySystemAndIterationCap) {
  const PoissonProblem tiny = boxPoisson(3);  // 27 unknowns: the coarsest solve is the whole system
  CompositeMgpcgOptions exact = tight();
  exact.precision = VcyclePrecision::Double;  // M^-1 = A^-1 to double rounding: one iteration
  const CompositeMgpcg direct(tiny.hierarchy, exact);
  EXPECT_EQ(direct.levelCount(), 1);
  std::vector<double> b = rightHandSides(tiny, 4), x(b.size());
  SolveReport r = direct.solve(b.data(), x.data(), 4);
  EXPECT_TRUE(r.allConverged());
  EXPECT_LE(r.iterations, 1);
  std::fill(b.begin(), b.end(), 0.0);
  r = direct.solve(b.data(), x.data(), 4);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(std::all_of(x.begin(), x.end(), [](double v) { return v == 0.0; }));

  const PoissonProblem pb = lShapePoisson(15);
  CompositeMgpcgOptions o = tight(1e-14);
  o.maxIterations = 2;
  const CompositeMgpcg capped(pb.hierarchy, o);
  b = rightHandSides(pb, 1);
  x.assign(b.size(), 0.0);
  r = capped.solve(b.data(), x.data(), 1);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_FALSE(r.lanes[0].converged);
}

// Level k+1 with node 0 duplicated (a new last node with the same trilinear weights): P_k's
// columns are dependent, so A_{k+1} = P_k^T A_k P_k is only semidefinite.
CompositeHierarchy withDuplicatedNode(const CompositeHierarchy& h, std::size_t k) {
  CompositeHierarchy q = h;
  const CsrMatrix& P = h.prolongation[k];
  CsrMatrix out;
  out.rows = P.rows;
  out.cols = P.cols + 1;
  for (std::int32_t r = 0; r < P.rows; ++r) {
    double w0 = 0.0;
    for (std::int64_t e = P.rowStart[r]; e < P.rowStart[r + 1]; ++e) {
      out.column.push_back(P.column[e]);
      out.value.push_back(P.value[e]);
      if (P.column[e] == 0) w0 = P.value[e];
    }
    if (w0 != 0.0) {
      out.column.push_back(P.cols);
      out.value.push_back(w0);
    }
    out.rowStart.push_back(std::int64_t(out.column.size()));
  }
  q.prolongation[k] = out;
  if (k + 1 < q.prolongation.size()) {  // the new node interpolates like node 0
    CsrMatrix& N = q.prolongation[k + 1];
    for (std::int64_t e = N.rowStart[0]; e < N.rowStart[1]; ++e) {
      N.column.push_back(N.column[std::size_t(e)]);
      N.value.push_back(N.value[std::size_t(e)]);
    }
    N.rows += 1;
    N.rowStart.push_back(std::int64_t(N.column.size()));
  }
  return q;
}

TEST(CompositeMgpcg, DependentProlongationColumnsAreTolerated) {
  const PoissonProblem pb = lShapePoisson(31);
  const int base = iterationsFor(pb, tight(), 4);
  int shifted = 0;
  for (std::size_t k = 0; k < 3; ++k) {  // the levels the default options use (the 3rd is the coarsest)
    PoissonProblem q = pb;
    q.hierarchy = withDuplicatedNode(pb.hierarchy, k);
    const CompositeMgpcg solver(q.hierarchy, tight());
    shifted += solver.coarsestIsShifted();
    const int it = iterationsFor(q, tight(), 4);
    std::printf("[ composite ] node 0 of level %zu duplicated: %d iterations (%d without), coarsest shifted: %d\n", k + 1, it, base,
                int(solver.coarsestIsShifted()));
    EXPECT_LE(it, base + 2) << "level " << k + 1;
  }
  EXPECT_GE(shifted, 1);  // the singular coarsest level was detected and shifted
}

}  // namespace
}  // namespace cagebake::harmonic
