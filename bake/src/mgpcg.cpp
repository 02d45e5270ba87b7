// MGPCG with many right-hand sides (see mgpcg.h and docs/harmonic.md "Solver structure"): the
// facade that validates the options, builds the hierarchy (multigrid_hierarchy.h) and the
// coarsest solve (coarsest_solve.h) once, and runs lane_pcg.h's CG preconditioned by one
// V-cycle (multigrid_vcycle.h) with the chosen smoother policy (multigrid_smoother.h) at a
// compiled lane width.
#include "cagebake/bake/mgpcg.h"

#include "coarsest_solve.h"
#include "lane_pcg.h"
#include "multigrid_hierarchy.h"
#include "multigrid_vcycle.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace cagebake::harmonic {

using multigrid::VReal;
static_assert(std::is_same_v<VReal, Mgpcg::VReal>, "one V-cycle precision");
static_assert(multigrid::kPcgReductionChunk == Mgpcg::kReductionChunk, "one reduction chunk");

namespace {

constexpr int kMaxLanes = 64;

// Calls f(std::integral_constant<int, L>) for the compiled lane widths (1, 4, 8, 16, 32, 64:
// vector kernels, lane_vector.h); compiledWidth: the smallest of them >= lanes. Workspaces are
// always of a compiled width (other widths are zero-padded to one, see Mgpcg::solve).
constexpr int compiledWidth(int lanes) { return multigrid::compiledWidthOf<1, 4, 8, 16, 32, 64>(lanes); }
template <class F>
void dispatchLanes(int lanes, F&& f) {
  multigrid::dispatchWidth<1, 4, 8, 16, 32, 64>("Mgpcg", lanes, std::forward<F>(f));
}

// Calls f(lane width constant, V-cycle preconditioner) for the workspace's width and the
// options' smoother policy.
template <class F>
void withVcycle(const multigrid::MultigridHierarchy& h, const multigrid::CoarsestCholesky& coarsest, const MgpcgOptions& o,
                int lanes, multigrid::VcycleBuffers& buffers, F&& f) {
  const multigrid::SmootherSchedule schedule{o.fullSweeps, o.boundarySweeps};
  dispatchLanes(lanes, [&](auto lc) {
    constexpr int L = decltype(lc)::value;
    if (o.smoother == Smoother::RedBlackGaussSeidel) {
      const multigrid::RedBlackGaussSeidelSmoother smoother(schedule);
      f(lc, multigrid::Vcycle<L, multigrid::RedBlackGaussSeidelSmoother>(h, coarsest, smoother, buffers));
    } else {
      const multigrid::DampedJacobiSmoother smoother(schedule);
      f(lc, multigrid::Vcycle<L, multigrid::DampedJacobiSmoother>(h, coarsest, smoother, buffers));
    }
  });
}

// Refuses options outside their documented ranges (std::invalid_argument); returns them with
// maxCoarsestUnknowns raised to >= 1.
MgpcgOptions validated(MgpcgOptions o) {
  if (!(o.tolerance >= 0.0)) throw std::invalid_argument("Mgpcg: negative tolerance");
  if (o.maxIterations < 0) throw std::invalid_argument("Mgpcg: negative iteration cap");
  if (o.fullSweeps < 0 || o.boundarySweeps < 0) throw std::invalid_argument("Mgpcg: negative sweep count");
  if (!(o.omega > 0.0 && o.omega < 1.0)) throw std::invalid_argument("Mgpcg: omega must be in (0, 1)");
  if (!(o.sorOmega > 0.0 && o.sorOmega < 2.0)) throw std::invalid_argument("Mgpcg: sorOmega must be in (0, 2)");
  if (!(o.coarseBoundaryWeight >= 0.0)) throw std::invalid_argument("Mgpcg: negative coarse boundary weight");
  o.maxCoarsestUnknowns = std::max<std::int32_t>(o.maxCoarsestUnknowns, 1);
  return o;
}

}  // namespace

void keepWorse(LaneReport& lane, const LaneReport& other) {
  lane.converged = lane.converged && other.converged;
  lane.breakdown = lane.breakdown || other.breakdown;
  lane.residual = std::max(lane.residual, other.residual);
  lane.residualAbsolute = std::max(lane.residualAbsolute, other.residualAbsolute);
}

bool SolveReport::allConverged() const {
  return std::all_of(lanes.begin(), lanes.end(), [](const LaneReport& l) { return l.converged; });
}

class Mgpcg::Workspace {
 public:
  Workspace(const multigrid::MultigridHierarchy& h, int requestedLanes, bool jacobi)
      : lanes(compiledWidth(requestedLanes)),
        requested(requestedLanes),
        pcg(h.finest().n, std::size_t(lanes)),
        vcycle(h, std::size_t(lanes), jacobi) {}
  int lanes = 0;      // the kernels' width (a compiled one)
  int requested = 0;  // the caller's: its b and x are zero-padded to lanes when narrower
  multigrid::PcgBuffers pcg;
  multigrid::VcycleBuffers vcycle;
  std::size_t bytes = 0;
};

Mgpcg::~Mgpcg() = default;

Mgpcg::Mgpcg(const LaplaceSystem& system, const MgpcgOptions& options) : system_(system), options_(validated(options)) {
  multigrid::HierarchyOptions h;
  h.maxCoarsestUnknowns = options_.maxCoarsestUnknowns;
  h.coarseBoundaryWeight = options_.coarseBoundaryWeight;
  h.relaxation = options_.smoother == Smoother::Jacobi ? options_.omega : options_.sorOmega;
  hierarchy_ = std::make_unique<multigrid::MultigridHierarchy>(system, h);
  coarsest_ = std::make_unique<multigrid::CoarsestCholesky>(hierarchy_->coarsest());
}

int Mgpcg::levelCount() const { return hierarchy_->size(); }
std::int32_t Mgpcg::levelSize(int level) const {
  if (level < 0 || level >= hierarchy_->size()) throw std::out_of_range("Mgpcg::levelSize: no level " + std::to_string(level));
  return hierarchy_->level(level).n;
}

std::size_t Mgpcg::hierarchyBytes() const { return coarsest_->bytes() + hierarchy_->bytes(); }

std::size_t Mgpcg::workspaceBytes(int lanes) const {
  const std::size_t L = std::size_t(compiledWidth(lanes));
  const std::int32_t n0 = hierarchy_->finest().n;
  std::size_t b = multigrid::PcgBuffers::bytes(n0, L);                       // r, p, q, partial sums
  if (L != std::size_t(lanes)) b += 2 * std::size_t(n0) * L * 8;              // padded b, x
  b += multigrid::VcycleBuffers::bytes(*hierarchy_, L, options_.smoother == Smoother::Jacobi);
  return b;
}

std::size_t Mgpcg::estimateBytes(std::int64_t unknowns, int lanes) {
  const double U = static_cast<double>(std::max<std::int64_t>(unknowns, 0));
  const double L = static_cast<double>(compiledWidth(lanes));
  const double padded = compiledWidth(lanes) != lanes ? 2.0 * 8.0 * L * U : 0.0;  // b and x at the compiled width
  // Hierarchy: ~80 B per cell (coord, omega/diag, parents, gather lists, boundary and colour
  // lists) over levels summing to at most 4/3. Workspace: r, p, q, x0, x1, res on level 0, b,
  // x0, x1, res on the coarser ones (levels at most 1/4 of the one below: 4/3 more vectors in
  // all; x1 only for the Jacobi smoother, so an upper bound).
  const double hierarchy = 80.0 * U * 4.0 / 3.0 + 512.0 * 512.0 * 8.0;
  const double work = 8.0 * L * U * (6.0 + 4.0 / 3.0);
  return static_cast<std::size_t>(hierarchy + work + padded);
}

int Mgpcg::paddedWidth(int lanes) { return compiledWidth(lanes); }
int Mgpcg::kernelWidthAtMost(int lanes) {
  int w = 1;
  for (int c : {4, 8, 16, 32, 64})
    if (c <= lanes) w = c;
  return w;
}

void Mgpcg::WorkspaceDeleter::operator()(Workspace* w) const { delete w; }

Mgpcg::WorkspacePtr Mgpcg::makeWorkspace(int lanes) const {
  if (lanes < 1 || lanes > kMaxLanes)
    throw std::invalid_argument("Mgpcg: lanes must be in [1, " + std::to_string(kMaxLanes) + "], got " + std::to_string(lanes));
  WorkspacePtr ws(new Workspace(*hierarchy_, lanes, options_.smoother == Smoother::Jacobi));
  ws->bytes = workspaceBytes(lanes);
  return ws;
}

// A workspace from makeWorkspace of a solver with this hierarchy and smoother (Gauss-Seidel
// ones lack the Jacobi buffers): anything else is a caller's bug, refused before any write.
void Mgpcg::checkWorkspace(const Workspace& ws) const {
  const std::size_t n0 = std::size_t(hierarchy_->finest().n), L = std::size_t(ws.lanes);
  const auto& level = ws.vcycle.level;
  bool ok = int(level.size()) == hierarchy_->size() && ws.pcg.r.size() == n0 * L && level[0].b.size() == n0 * L;
  if (ok && options_.smoother == Smoother::Jacobi && hierarchy_->size() > 1) ok = level[0].x1.size() == n0 * L;
  if (!ok) throw std::invalid_argument("Mgpcg: workspace made by another solver");
}

void Mgpcg::applyPreconditioner(const double* r, double* z, Workspace& ws) const {
  checkWorkspace(ws);
  const std::int32_t n0 = hierarchy_->finest().n;
  const std::size_t n = std::size_t(n0), L = std::size_t(ws.requested), P = std::size_t(ws.lanes);
  std::vector<double> padded;
  if (L != P) {
    padded.resize(n * P);
    multigrid::copyLaneRows(r, L, padded.data(), P, n);
    r = padded.data();
  }
  withVcycle(*hierarchy_, *coarsest_, options_, ws.lanes, ws.vcycle, [&](auto, const auto& vcycle) {
    multigrid::roundLanes(r, n0, P, vcycle.input());
    const VReal* out = vcycle.apply();
    for (std::size_t i = 0; i < n; ++i) std::copy(out + i * P, out + i * P + L, z + i * L);
  });
}

SolveReport Mgpcg::solve(const double* b, double* x, int lanes, const SolveControl& control) const {
  auto ws = makeWorkspace(lanes);
  return solve(b, x, *ws, control);
}

SolveReport Mgpcg::solve(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  checkWorkspace(ws);
  // A width without a kernel runs zero-padded to the next compiled one (lane_pcg.h solvePadded).
  return multigrid::solvePadded(std::size_t(hierarchy_->finest().n), ws.lanes, ws.requested, b, x, control,
                                [&](const double* bc, double* xc) { return solveCompiled(bc, xc, ws, control); });
}

SolveReport Mgpcg::solveCompiled(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  const multigrid::PcgSettings settings = multigrid::pcgSettings(options_, control);
  const multigrid::LevelOperator A(hierarchy_->finest());
  SolveReport report;
  withVcycle(*hierarchy_, *coarsest_, options_, ws.lanes, ws.vcycle, [&](auto lc, const auto& vcycle) {
    constexpr int L = decltype(lc)::value;
    multigrid::LanePcg<L, multigrid::LevelOperator, std::decay_t<decltype(vcycle)>> pcg(A, vcycle, ws.pcg, settings);
    report = pcg.solve(b, x, control.initialGuess);
  });
  return report;
}

}  // namespace cagebake::harmonic
