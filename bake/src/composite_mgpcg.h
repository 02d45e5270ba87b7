// Multigrid-preconditioned conjugate gradients over a composite (adaptive) grid given as CSR
// matrices (csr_matrix.h CompositeHierarchy), many right-hand sides ("lanes") at once.
// docs/harmonic.md "Composite solver".
//
// Inputs: the composite operator A_0 (n_0 x n_0, symmetric positive definite; only its pattern's
// symmetry is checked) and prolongations P_k (n_k x n_{k+1}; with dependent columns A_{k+1} is
// only semidefinite: smoothing copes, and a singular coarsest level is factored with a small
// shift, composite_coarsest.h). Index space: whatever numbering the hierarchy uses.
//
// Setup (the constructor): the Galerkin operators A_{k+1} = P_k^T A_k P_k (galerkin_product.h:
// TBB-parallel, fixed summation order, exactly symmetric) until a level has at most
// maxCoarsestUnknowns rows (or the prolongations run out); that level is factored with Eigen
// (composite_coarsest.h: dense LLT up to denseCoarsestBelow rows, else SimplicialLDLT).
// Restriction is R_k = P_k^T. The V-cycle stores its matrices and vectors in Real (float by
// default: it only preconditions; CG stays in double on the caller's A_0). A_0 and the P_k are
// not copied: the V-cycle reads the hierarchy's doubles and rounds each to Real as it reads it
// (the same bits as a rounded copy; P's dyadic weights are exact in float).
//
// Preconditioner: one V-cycle, symmetric: per level pre-smoothing from x = 0, r = b - A x, the
// V-cycle of the next level on R r, x += P x_c, post-smoothing, the adjoint of the pre one
// (csr_smoother.h); the coarsest level is solved exactly. So M^-1 is a fixed symmetric linear
// operator (to Real rounding: measured |v.Mu - u.Mv| <= 2.4e-9 of sum |v_i (Mu)_i| in float,
// 2e-16 in double) and positive definite when each smoother converges in the A-norm: SOR for
// any omega in (0, 2), Chebyshev on an interval containing the top of the spectrum (Gershgorin's
// bound), Jacobi with jacobiOmega < 1 (scaled per level by 2 / Gershgorin's bound on
// lambda_max(D^-1 A): the 27-point Galerkin levels have lambda_max ~3.56, a fixed 0.8 would
// exceed 2 / lambda_max there).
//
// CG, stopping, reports: bake/src/lane_pcg.h, the uniform solver's (mgpcg.h "Stopping"): lane k
// stops when ||S r_k||_inf <= tolerance * toleranceScale * ||S b_k||_inf, S = D^-1 (default) or I;
// each lane has its own scalars, stopping test and LaneReport (true residual at the end).
//
// Lanes: compiled widths 1, 4, 8, 16 (lane_vector.h); other widths up to 16 are zero-padded to
// the next one (the padding lanes have b = 0: no iterations, no effect on the others). Each lane's
// arithmetic is independent of the other lanes: a block gives bitwise the single-lane results.
//
// Determinism: every element is computed by a fixed sequence of IEEE operations; reductions run
// over fixed chunks combined in order; Eigen's factorisations are serial. Results are bitwise
// identical for any number of TBB threads.
//
// Errors: the constructor throws std::invalid_argument for a malformed or mismatched hierarchy
// (naming the matrix: "matrix", "prolongation[k]"), a non-positive diagonal, or options out of
// range; std::runtime_error when the coarsest matrix is not positive semidefinite (a singular
// one is shifted, coarsestIsShifted()). makeWorkspace throws std::invalid_argument for lanes
// outside [1, 16]; solve with another solver's workspace throws std::invalid_argument.
#pragma once

#include "csr_matrix.h"

#include "cagebake/bake/mgpcg.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace cagebake::harmonic {

// The V-cycle's smoother (docs/harmonic.md "Composite solver": chosen by measurement).
enum class CompositeSmoother {
  Jacobi,                  // damped, jacobiOmega x 2 / (Gershgorin bound) per level, `sweeps` sweeps
  Chebyshev,               // degree `sweeps` on [lambdaMax / chebyshevRatio, lambdaMax] of D^-1 A (Gershgorin)
  MulticolourGaussSeidel,  // greedy colouring; forward colours before, backward after (SSOR)
};

enum class VcyclePrecision { Single, Double };

struct CompositeMgpcgOptions {
  double tolerance = 1e-6;
  StoppingNorm norm = StoppingNorm::DiagonalScaled;
  int maxIterations = 200;
  CompositeSmoother smoother = CompositeSmoother::MulticolourGaussSeidel;
  int sweeps = 2;              // per side (pre and post): sweeps, or the Chebyshev degree; >= 0
  double jacobiOmega = 0.8;    // in (0, 1)
  double sorOmega = 1.0;       // in (0, 2)
  // > 1; the interval's top is Gershgorin's bound on lambda_max(D^-1 A) (never below it).
  double chebyshevRatio = 8.0;
  std::int32_t maxCoarsestUnknowns = 512;  // >= 1
  std::int32_t denseCoarsestBelow = 1024;  // dense LLT up to this many rows, else sparse LDLT
  VcyclePrecision precision = VcyclePrecision::Single;
};

// Level sizes for a memory estimate before the hierarchy's matrices exist.
struct CompositeLevelShape {
  std::int64_t unknowns = 0;              // n_k
  std::int64_t prolongationNonZeros = 0;  // nnz(P_k) to the next level (0 on the last)
};

class CompositeMgpcg {
 public:
  static constexpr int kMaxLanes = 16;

  // Builds the Galerkin hierarchy and the coarsest factor. The hierarchy must outlive the
  // solver (CG uses hierarchy.matrix in place).
  explicit CompositeMgpcg(const CompositeHierarchy& hierarchy, const CompositeMgpcgOptions& options = {});
  ~CompositeMgpcg();
  CompositeMgpcg(const CompositeMgpcg&) = delete;
  CompositeMgpcg& operator=(const CompositeMgpcg&) = delete;

  // Buffers for `lanes` right-hand sides; reuse across blocks of the same width.
  class Workspace;
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  WorkspacePtr makeWorkspace(int lanes) const;

  // Solves A_0 x = b, b and x n_0 x lanes row-major; x overwritten (from 0 unless
  // control.initialGuess).
  SolveReport solve(const double* b, double* x, int lanes, const SolveControl& control = {}) const;
  SolveReport solve(const double* b, double* x, Workspace& ws, const SolveControl& control = {}) const;

  // z = M^-1 r, one V-cycle (r, z n_0 x the workspace's lanes; exposed for symmetry tests).
  void applyPreconditioner(const double* r, double* z, Workspace& ws) const;

  int levelCount() const;                       // MG levels used, the coarsest included
  std::int32_t levelSize(int level) const;      // rows of A_level
  std::int64_t levelNonZeros(int level) const;  // nnz of A_level
  int colourCount(int level) const;             // Gauss-Seidel colours (0 for other smoothers)
  bool coarsestIsDense() const;
  // The coarsest matrix was numerically singular and is factored with a 1e-8 relative diagonal
  // shift (composite_coarsest.h): a prolongation has dependent columns.
  bool coarsestIsShifted() const;
  double setupSeconds() const { return setupSeconds_; }

  std::size_t hierarchyBytes() const;          // what the solver holds (not the caller's A_0, P_k)
  std::size_t workspaceBytes(int lanes) const;  // a Workspace of this width
  // Pre-allocation estimates of hierarchyBytes + the larger of workspaceBytes(lanes) and the
  // setup's transient peak (the double Galerkin product, its transpose, one P^T; freed before
  // any workspace exists); lanes = 0: hierarchyBytes alone. From the finest matrix's size
  // and the level shapes (coarse matrices assumed max(27, nnz_0 / n_0) entries per row, capped
  // at n_k^2: the trilinear Galerkin stencil on uniform regions has 27).
  static std::size_t estimateBytes(std::int64_t fineNonZeros, const std::vector<CompositeLevelShape>& levels, int lanes,
                                   const CompositeMgpcgOptions& options = {});
  static std::size_t estimateBytes(const CompositeHierarchy& hierarchy, int lanes, const CompositeMgpcgOptions& options = {});
  // The compiled width solve(b, x, lanes) runs at: the smallest of 1, 4, 8, 16 >= lanes.
  static int paddedWidth(int lanes);

  const CompositeMgpcgOptions& options() const { return options_; }

 private:
  template <class Real>
  struct Levels;
  template <class Real>
  void build(const CompositeHierarchy& h);
  template <class F>
  void withPrecision(F&& f) const;
  void checkWorkspace(const Workspace& ws) const;
  SolveReport solveCompiled(const double* b, double* x, Workspace& ws, const SolveControl& control) const;

  const CompositeHierarchy& hierarchy_;
  CompositeMgpcgOptions options_;
  std::unique_ptr<Levels<float>> single_;
  std::unique_ptr<Levels<double>> double_;
  double setupSeconds_ = 0.0;
};

}  // namespace cagebake::harmonic
