// Multigrid-preconditioned conjugate gradients for the harmonic Laplace system (McAdams,
// Sifakis & Teran, SCA 2010), many right-hand sides ("lanes") at once. docs/harmonic.md.
//
// Data layout: every vector is #U x lanes, row-major ([unknown][lane]); CG's are double, the
// V-cycle's float (VReal: it only preconditions, and half the bytes is half the memory traffic
// and twice the lanes per vector instruction). One pass over the topology serves all lanes;
// each lane has its own CG scalars (rho, alpha, beta), its own stopping test and its own report.
// Widths 1, 4, 8, 16, 32 and 64 have compiled (vector) kernels; other widths are zero-padded up
// to one (solve, applyPreconditioner). The implementation is split by job (bake/src:
// multigrid_hierarchy, multigrid_smoother, coarsest_solve, multigrid_vcycle, lane_pcg;
// docs/harmonic.md "Solver structure").
//
// Preconditioner: one V-cycle.
//  - Level 0 is the system itself (variable diagonal from the cuts). Level l+1 is the 2x2x2
//    coarsening of level l's active cells (a coarse cell is active if any child is), with the
//    plain 7-point stencil scaled to the coarse spacing (A = 4^-l (6 I - adjacency), zero
//    Dirichlet outside) plus, on the diagonal, coarseBoundaryWeight x diag(R E P), E = the
//    finer level's diagonal minus its plain 7-point one (the cut terms 1/theta - 1 >= 0): the
//    Galerkin product's diagonal holds ~1/4 of its row sum (sum w^2 / sum w = 0.244 for the
//    trilinear weights), so weight 2 keeps about half of what the boundary adds per row. Until
//    a level has <= maxCoarsestUnknowns cells; that level is solved exactly by a dense
//    Cholesky factorisation (no coarsening at all when #U is that small).
//  - Transfers: cell-centred trilinear prolongation P (weights 27, 9, 3, 1 / 64 from the 8
//    nearest coarse cells, inactive ones contribute 0) and restriction R = P^T / 8.
//  - Smoother (Smoother): red-black Gauss-Seidel by default, over-relaxed (sorOmega), fullSweeps
//    sweeps (each: the even cells, then the odd ones, in place) before the coarse correction and
//    the same half sweeps in reverse order after it; optionally boundarySweeps extra sweeps over the boundary cells
//    (a missing neighbour), 0 by default. Or damped Jacobi (omega), the former default.
//  Symmetry: each smoothing step is x += B_k (b - A x) with B_k diagonal (symmetric; for a
//  Gauss-Seidel half sweep sorOmega D^-1 on one colour, 0 on the other, exact because a colour's cells
//  are never neighbours); the post sequence is the pre sequence reversed, the coarse correction
//  P A_c^-1 R = P A_c^-1 P^T / 8 is symmetric and the coarsest solve is exact, so the V-cycle is
//  a fixed symmetric linear operator (up to float rounding, ~1e-9 relative measured: CG in
//  double is unaffected). It is positive definite in practice (a forward-then-backward pair of
//  SOR half sweeps with sorOmega in (0, 2), and Jacobi with omega < 1, are A-norm convergent; a
//  single half sweep is only non-expansive). CG checks r.z > 0 and p.Ap > 0 per lane and reports a
//  breakdown (lane not converged) instead of dividing by them.
//
// Stopping: lane k stops when ||S r_k||_inf <= tolerance * ||S b_k||_inf (recursive residual),
// S = D^-1 (StoppingNorm::DiagonalScaled, default) or S = I (StoppingNorm::Plain, the
// literal rule of methods.md; see StoppingNorm for why it is not the default). The report holds the iterations taken and the true residual
// ||S (b - A x)||_inf / ||S b||_inf computed at the end; converged means that true residual
// meets the tolerance. The ERROR reached is larger than the tolerance: ||A^-1|| grows like the
// squared domain size in voxels and ||b||_inf like 1/theta_min. Measured (docs/harmonic.md):
// tol 1e-6 gives |sum u - 1| ~ 2e-6..2e-5 over 8 hat lanes on a sphere (n = 16..96), tol 1e-8
// gives <= 1e-7 for 3-4 more iterations; choose tol from the error bar, not the residual. A lane with
// b = 0 gets x = 0 and 0 iterations. After maxIterations the remaining lanes are reported as
// not converged with the residual reached.
//
// Parallelism and determinism: TBB parallel loops over cells; every element is computed by a
// fixed sequence of operations, and reductions (dot products) are done over fixed chunks of
// kReductionChunk unknowns whose partial sums are then added in chunk order, so the results
// are bitwise identical for any number of threads. No heap allocation inside the iteration
// loop (all buffers live in a Workspace).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "cagebake/bake/laplace_system.h"

namespace cagebake::harmonic {

namespace multigrid {
class MultigridHierarchy;
class CoarsestCholesky;
}  // namespace multigrid

// Norm of the stopping test (see the header comment).
enum class StoppingNorm {
  // ||D^-1 r||_inf <= tol * ||D^-1 b||_inf, D = diag(A) (default): the largest change one
  // Jacobi step would make, in units of the boundary data (D^-1 b is a weighted mean of
  // boundary values), so it does not depend on the smallest cut fraction.
  DiagonalScaled,
  // ||r||_inf <= tol * ||b||_inf, literally methods.md's rule. ||b||_inf grows like
  // 1/theta_min (b_i ~ g/theta), so the error reached depends on the smallest theta in the
  // domain: measured, it misses |u - f| <= 10 tol max|f| for linear data (docs/harmonic.md).
  Plain,
};

// The V-cycle's smoother (docs/harmonic.md "Smoother").
enum class Smoother {
  // Gauss-Seidel over the cells with even, then odd coordinate sum (x + y + z); the post
  // sweeps take the colours in the opposite order. The 7-point stencil couples only cells of
  // opposite colour, so each half sweep is parallel and its result independent of the order.
  RedBlackGaussSeidel,
  // Damped Jacobi with omega.
  Jacobi,
};

struct MgpcgOptions {
  double tolerance = 1e-6;
  StoppingNorm norm = StoppingNorm::DiagonalScaled;
  int maxIterations = 200;
  Smoother smoother = Smoother::RedBlackGaussSeidel;
  double omega = 2.0 / 3.0;  // Jacobi only
  // Gauss-Seidel only: each half sweep is x += sorOmega D^-1 (b - A x) on its colour (symmetric
  // SOR; A-norm convergent for any value in (0, 2)). 1.3: bakes at 128 (Ogre / ManHead / SpikyBox
  // / WireSphere) took 10 / 13 / 10 / 11 iterations at 1, 9 / 12 / 9 / 10 at 1.2, 9 / 11 / 9 / 9
  // at 1.3, 10 / 11 / 10 / 9 at 1.4 (docs/harmonic.md "Smoother").
  double sorOmega = 1.3;
  int fullSweeps = 2;
  // Extra sweeps over the boundary cells: 0 with Gauss-Seidel (the bakes at 128 took as many
  // iterations with 1 or 2, docs/harmonic.md "Smoother"); the Jacobi smoother needed 2.
  int boundarySweeps = 0;
  // 64: the dense coarsest solve was ~1/3 of a V-cycle at 512 cells on small grids (Ogre at 64).
  std::int32_t maxCoarsestUnknowns = 64;
  // How much of the fine boundary terms the coarse levels see (header comment, "Level l+1"):
  // 0 is the plain rediscretisation. 2: measured best on the four qmvc cages at 128
  // (docs/harmonic.md "Coarse levels"), with Jacobi: 17/20/17/17 -> 11/16/11/12 iterations at a
  // 1e-8 residual target; with Gauss-Seidel on the Ogre at 128 (the bake's 1e-9): 15 / 12 / 11 /
  // 10 for weights 0 / 0.5 / 1 / 2.
  double coarseBoundaryWeight = 2.0;
};

struct LaneReport {
  int iterations = 0;
  double residual = 0.0;          // ||S (b - A x)||_inf / ||S b||_inf in the stopping norm (0 when b = 0)
  double residualAbsolute = 0.0;  // ||b - A x||_inf (unscaled)
  bool converged = false;
  bool breakdown = false;         // stopped because r.z <= 0 or p.Ap <= 0 (should not happen)
};

// Folds `other` (a second solve of the same lane) into `lane`: converged only if both are, a
// breakdown if either had one, the larger residual; iterations stay lane's.
void keepWorse(LaneReport& lane, const LaneReport& other);

struct SolveReport {
  std::vector<LaneReport> lanes;
  int iterations = 0;  // CG iterations run (the maximum over lanes)
  bool allConverged() const;
};

// Per-call variations of a solve: the stopping tolerance times toleranceScale; with
// initialGuess, x on entry is the starting point (else 0). The stopping test is still relative
// to b, so a good guess saves iterations; a lane already within it takes none.
struct SolveControl {
  double toleranceScale = 1.0;
  bool initialGuess = false;
};

class Mgpcg {
 public:
  static constexpr std::int32_t kReductionChunk = 2048;

  // Builds the multigrid hierarchy (independent of the right-hand sides). The system must
  // outlive the solver.
  explicit Mgpcg(const LaplaceSystem& system, const MgpcgOptions& options = {});
  ~Mgpcg();
  Mgpcg(const Mgpcg&) = delete;
  Mgpcg& operator=(const Mgpcg&) = delete;

  // Buffers for solving `lanes` right-hand sides; reuse it across blocks of the same width.
  class Workspace;
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;
  };
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  WorkspacePtr makeWorkspace(int lanes) const;

  // Solves A x = b for lanes right-hand sides: b and x are #U x lanes row-major. x is
  // overwritten (the initial guess is 0 unless control.initialGuess).
  SolveReport solve(const double* b, double* x, int lanes, const SolveControl& control = {}) const;
  SolveReport solve(const double* b, double* x, Workspace& ws, const SolveControl& control = {}) const;

  // z = M^-1 r (one V-cycle), r and z #U x lanes (exposed for tests of symmetry).
  void applyPreconditioner(const double* r, double* z, Workspace& ws) const;

  int levelCount() const;
  std::int32_t levelSize(int level) const;
  std::size_t hierarchyBytes() const;
  // Bytes of a Workspace for this hierarchy and lane count.
  std::size_t workspaceBytes(int lanes) const;
  // A pre-allocation estimate of hierarchy + workspace for #U unknowns and lanes (an upper
  // bound in practice: assumes every level is 1/4 of the one below, which thin domains reach
  // and bulky ones beat).
  static std::size_t estimateBytes(std::int64_t unknowns, int lanes);
  // The width solve(b, x, lanes) runs at: the smallest compiled width (1, 4, 8, 16, 32, 64)
  // >= lanes. Other widths are zero-padded to it (a copy of b and x at that width).
  static int paddedWidth(int lanes);
  // The widest compiled width <= lanes (>= 1): blocks of this width need no padding.
  static int kernelWidthAtMost(int lanes);

  const MgpcgOptions& options() const { return options_; }

  // The V-cycle's precision (single: see multigrid_level.h); CG is double.
  using VReal = float;

 private:
  void checkWorkspace(const Workspace& ws) const;
  // solve() at the workspace's compiled width (b and x of that width).
  SolveReport solveCompiled(const double* b, double* x, Workspace& ws, const SolveControl& control) const;

  const LaplaceSystem& system_;
  MgpcgOptions options_;
  std::unique_ptr<multigrid::MultigridHierarchy> hierarchy_;
  std::unique_ptr<multigrid::CoarsestCholesky> coarsest_;
};

}  // namespace cagebake::harmonic
