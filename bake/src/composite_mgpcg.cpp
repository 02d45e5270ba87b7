// Composite MGPCG over CSR (composite_mgpcg.h): the facade that validates the hierarchy and
// the options, builds the Galerkin levels (galerkin_product.h) and the coarsest factor
// (composite_coarsest.h) once, and runs lane_pcg.h's CG preconditioned by one symmetric V-cycle
// (csr_smoother.h) at a compiled lane width and the chosen V-cycle precision.
#include "composite_mgpcg.h"

#include "composite_coarsest.h"
#include "csr_level.h"
#include "csr_smoother.h"
#include "galerkin_product.h"
#include "lane_pcg.h"
#include "parallel_buffer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace cagebake::harmonic {

using composite::CsrLevel;
using composite::CsrView;

namespace {

constexpr int compiledWidth(int lanes) { return multigrid::compiledWidthOf<1, 4, 8, 16>(lanes); }

template <class F>
void dispatchLanes(int lanes, F&& f) {
  multigrid::dispatchWidth<1, 4, 8, 16>("CompositeMgpcg", lanes, std::forward<F>(f));
}

composite::SmootherKind kindOf(CompositeSmoother s) {
  switch (s) {
    case CompositeSmoother::Jacobi: return composite::SmootherKind::Jacobi;
    case CompositeSmoother::Chebyshev: return composite::SmootherKind::Chebyshev;
    default: return composite::SmootherKind::MulticolourGaussSeidel;
  }
}

CompositeMgpcgOptions validated(CompositeMgpcgOptions o) {
  if (!(o.tolerance >= 0.0)) throw std::invalid_argument("CompositeMgpcg: negative tolerance");
  if (o.maxIterations < 0) throw std::invalid_argument("CompositeMgpcg: negative iteration cap");
  if (o.sweeps < 0) throw std::invalid_argument("CompositeMgpcg: negative sweep count");
  if (!(o.jacobiOmega > 0.0 && o.jacobiOmega < 1.0)) throw std::invalid_argument("CompositeMgpcg: jacobiOmega must be in (0, 1)");
  if (!(o.sorOmega > 0.0 && o.sorOmega < 2.0)) throw std::invalid_argument("CompositeMgpcg: sorOmega must be in (0, 2)");
  if (!(o.chebyshevRatio > 1.0)) throw std::invalid_argument("CompositeMgpcg: chebyshevRatio must be > 1");
  o.maxCoarsestUnknowns = std::max<std::int32_t>(o.maxCoarsestUnknowns, 1);
  return o;
}

std::vector<double> diagonalOf(const CsrMatrix& A, const char* what) {
  std::vector<double> d(std::size_t(A.rows), 0.0);
  for (std::int32_t i = 0; i < A.rows; ++i) {
    for (std::int64_t e = A.rowStart[i]; e < A.rowStart[i + 1]; ++e)
      if (A.column[e] == i) d[std::size_t(i)] = A.value[e];
    if (!(d[std::size_t(i)] > 0.0))
      throw std::invalid_argument(std::string(what) + ": diagonal entry " + std::to_string(i) + " is not positive");
  }
  return d;
}

// An upper bound of lambda_max(D^-1 A) (Gershgorin: max_i sum_j |a_ij| / a_ii). An upper bound,
// not an estimate from below (power iterations): a mode above the Chebyshev interval would be
// amplified and the V-cycle could lose definiteness (measured: 12 power iterations from a
// fixed vector underestimated it and CG broke down on the 63^3 box).
double gershgorinBound(const CsrMatrix& A, const std::vector<double>& d) {
  double hi = 0.0;
  for (std::int32_t i = 0; i < A.rows; ++i) {
    double s = 0.0;
    for (std::int64_t e = A.rowStart[i]; e < A.rowStart[i + 1]; ++e) s += std::abs(A.value[e]);
    hi = std::max(hi, s / d[std::size_t(i)]);
  }
  return hi;
}

// Greedy colouring in row order (serial, deterministic): each row takes the smallest colour
// none of its already coloured neighbours has. Rows of a colour are listed in increasing order.
void colourRows(const CsrMatrix& A, std::vector<std::int32_t>& colourStart, std::vector<std::int32_t>& rows) {
  const std::int32_t n = A.rows;
  std::vector<std::int32_t> colour(std::size_t(n), -1), seenBy;
  std::int32_t colours = 0;
  for (std::int32_t i = 0; i < n; ++i) {
    for (std::int64_t e = A.rowStart[i]; e < A.rowStart[i + 1]; ++e) {
      const std::int32_t c = colour[std::size_t(A.column[e])];
      if (c >= 0) seenBy[std::size_t(c)] = i;
    }
    std::int32_t c = 0;
    while (c < colours && seenBy[std::size_t(c)] == i) ++c;
    if (c == colours) {
      ++colours;
      seenBy.push_back(-1);
    }
    colour[std::size_t(i)] = c;
  }
  colourStart.assign(std::size_t(colours) + 1, 0);
  for (std::int32_t c : colour) ++colourStart[std::size_t(c) + 1];
  for (std::int32_t c = 0; c < colours; ++c) colourStart[c + 1] += colourStart[c];
  rows.resize(std::size_t(n));
  std::vector<std::int32_t> next(colourStart.begin(), colourStart.end() - 1);
  for (std::int32_t i = 0; i < n; ++i) rows[std::size_t(next[std::size_t(colour[std::size_t(i)])]++)] = i;
}

std::size_t vectorsBytes(const std::vector<std::int64_t>& n, std::size_t L, std::size_t realSize) {
  std::size_t b = 0;
  for (std::size_t k = 0; k < n.size(); ++k) {
    const bool last = k + 1 == n.size();
    b += (last ? 2 : 4) * std::size_t(n[k]) * L * realSize;  // b, x [, spare, res]
    if (last) b += 2 * std::size_t(n[k]) * 8;                 // the coarsest solve's work
  }
  return b;
}

}  // namespace

// The levels in the V-cycle's precision, and the finest matrix as CG's operator.
template <class Real>
struct CompositeMgpcg::Levels {
  CsrView<double> A0;
  std::vector<double> diag0;
  std::vector<CsrLevel<Real>> level;
  std::unique_ptr<composite::CoarsestSolve> coarsest;

  std::size_t bytes() const {
    std::size_t b = diag0.size() * 8 + coarsest->bytes();
    for (const auto& l : level) b += l.bytes();
    return b;
  }
};

// The V-cycle's vectors for one precision.
template <class Real>
struct VcycleVectors {
  struct Level {
    detail::Buffer<Real> b, x0, spare, res;
    Real* x = nullptr;
  };
  std::vector<Level> level;
  std::vector<double> work;  // the coarsest solve's

  template <class Levels>
  void allocate(const Levels& h, std::size_t L) {
    level.resize(h.level.size());
    for (std::size_t k = 0; k < h.level.size(); ++k) {
      const std::size_t n = std::size_t(h.level[k].n);
      auto& lb = level[k];
      detail::parallelAssign(lb.b, n * L, Real(0));
      detail::parallelAssign(lb.x0, n * L, Real(0));
      if (k + 1 < h.level.size()) {
        detail::parallelAssign(lb.spare, n * L, Real(0));
        detail::parallelAssign(lb.res, n * L, Real(0));
      } else {
        work.assign(2 * n, 0.0);
      }
    }
  }
};

namespace {

// One V-cycle at lane width L as lane_pcg.h's preconditioner.
template <int L, class R, class Levels>
class CompositeVcycle {
 public:
  using Real = R;  // lane_pcg.h's Preconditioner::Real
  CompositeVcycle(const Levels& h, composite::SmootherKind kind, const composite::SmootherParameters& sp, VcycleVectors<Real>& buf)
      : h_(h), kind_(kind), sp_(sp), buf_(buf) {}

  Real* input() const { return buf_.level[0].b.data(); }
  const Real* apply() const {
    run(0, input());
    return buf_.level[0].x;
  }

 private:
  void run(std::size_t k, const Real* b) const {
    const CsrLevel<Real>& lv = h_.level[k];
    auto& lb = buf_.level[k];
    if (k + 1 == h_.level.size()) {
      h_.coarsest->solve(b, std::size_t(L), buf_.work.data(), lb.x0.data());
      lb.x = lb.x0.data();
      return;
    }
    composite::SmootherVectors<Real> v{lb.x0.data(), lb.spare.data(), lb.res.data()};
    composite::preSmooth<L>(kind_, lv, b, sp_, v);
    composite::csrResidual<L>(lv.A, static_cast<const Real*>(v.x), b, lb.res.data());
    auto& cb = buf_.level[k + 1];
    composite::csrMultiply<L>(lv.restriction, static_cast<const Real*>(lb.res.data()), cb.b.data());
    run(k + 1, cb.b.data());
    composite::csrMultiplyAdd<L>(lv.prolong, static_cast<const Real*>(cb.x), v.x);
    composite::postSmooth<L>(kind_, lv, b, sp_, v);
    lb.x = v.x;
  }

  const Levels& h_;
  composite::SmootherKind kind_;
  composite::SmootherParameters sp_;
  VcycleVectors<Real>& buf_;
};

}  // namespace

class CompositeMgpcg::Workspace {
 public:
  Workspace(std::int32_t n0, int requestedLanes)
      : lanes(compiledWidth(requestedLanes)), requested(requestedLanes), pcg(n0, std::size_t(lanes)) {}
  int lanes = 0;
  int requested = 0;
  multigrid::PcgBuffers pcg;
  VcycleVectors<float> single;
  VcycleVectors<double> dbl;
};

void CompositeMgpcg::WorkspaceDeleter::operator()(Workspace* w) const { delete w; }

CompositeMgpcg::~CompositeMgpcg() = default;

CompositeMgpcg::CompositeMgpcg(const CompositeHierarchy& hierarchy, const CompositeMgpcgOptions& options)
    : hierarchy_(hierarchy), options_(validated(options)) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options_.precision == VcyclePrecision::Single) build<float>(hierarchy);
  else build<double>(hierarchy);
  setupSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class Real>
void CompositeMgpcg::build(const CompositeHierarchy& h) {
  checkCsr(h.matrix, "matrix");
  if (h.matrix.rows != h.matrix.cols) throw std::invalid_argument("matrix: not square");
  for (std::size_t k = 0; k < h.prolongation.size(); ++k) {
    const std::string name = "prolongation[" + std::to_string(k) + "]";
    checkCsr(h.prolongation[k], name.c_str());
    const std::int32_t finer = k == 0 ? h.matrix.rows : h.prolongation[k - 1].cols;
    if (h.prolongation[k].rows != finer) throw std::invalid_argument(name + ": rows do not match the finer level's unknowns");
  }
  auto L = std::make_unique<Levels<Real>>();
  L->A0.assign(h.matrix, true);
  L->diag0 = diagonalOf(h.matrix, "matrix");
  const bool gaussSeidel = options_.smoother == CompositeSmoother::MulticolourGaussSeidel;
  const bool chebyshev = options_.smoother == CompositeSmoother::Chebyshev;
  CsrMatrix current;  // A_k in double for k >= 1 (level 0 is the caller's)
  for (std::size_t k = 0;; ++k) {
    const CsrMatrix& A = k == 0 ? h.matrix : current;
    const std::vector<double> d = k == 0 ? L->diag0 : diagonalOf(A, ("Galerkin level " + std::to_string(k)).c_str());
    L->level.emplace_back();
    CsrLevel<Real>& lv = L->level.back();
    lv.n = A.rows;
    lv.nonZeros = std::int64_t(A.value.size());
    const bool last = k == h.prolongation.size() || A.rows <= options_.maxCoarsestUnknowns;
    if (last) {
      L->coarsest = std::make_unique<composite::CoarsestSolve>(A, options_.denseCoarsestBelow);
      break;
    }
    if (k == 0) composite::borrowRounded(lv.A, h.matrix);
    else lv.A.assign(A, false);
    lv.invDiag.resize(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) lv.invDiag[i] = static_cast<Real>(1.0 / d[i]);
    if (gaussSeidel) colourRows(A, lv.colourStart, lv.colourRows);
    if (chebyshev || options_.smoother == CompositeSmoother::Jacobi) lv.lambdaMax = gershgorinBound(A, d);
    const CsrMatrix& P = h.prolongation[k];
    CsrMatrix Pt = transposeCsr(P);
    CsrMatrix next = galerkinProduct(A, P, Pt);
    composite::borrowRounded(lv.prolong, P);
    lv.restriction.assign(Pt, false);
    current = std::move(next);
  }
  if constexpr (std::is_same_v<Real, float>) single_ = std::move(L);
  else double_ = std::move(L);
}

template <class F>
void CompositeMgpcg::withPrecision(F&& f) const {
  if (single_) f(*single_);
  else f(*double_);
}

int CompositeMgpcg::levelCount() const {
  int n = 0;
  withPrecision([&](const auto& h) { n = int(h.level.size()); });
  return n;
}

std::int32_t CompositeMgpcg::levelSize(int level) const {
  if (level < 0 || level >= levelCount()) throw std::out_of_range("CompositeMgpcg::levelSize: no level " + std::to_string(level));
  std::int32_t n = 0;
  withPrecision([&](const auto& h) { n = h.level[std::size_t(level)].n; });
  return n;
}

std::int64_t CompositeMgpcg::levelNonZeros(int level) const {
  if (level < 0 || level >= levelCount()) throw std::out_of_range("CompositeMgpcg::levelNonZeros: no level " + std::to_string(level));
  std::int64_t nnz = 0;
  withPrecision([&](const auto& h) {
    const auto& lv = h.level[std::size_t(level)];
    nnz = lv.nonZeros;
  });
  return nnz;
}

int CompositeMgpcg::colourCount(int level) const {
  int c = 0;
  withPrecision([&](const auto& h) {
    const auto& cs = h.level.at(std::size_t(level)).colourStart;
    c = cs.empty() ? 0 : int(cs.size()) - 1;
  });
  return c;
}

bool CompositeMgpcg::coarsestIsDense() const {
  bool d = false;
  withPrecision([&](const auto& h) { d = h.coarsest->dense(); });
  return d;
}

bool CompositeMgpcg::coarsestIsShifted() const {
  bool d = false;
  withPrecision([&](const auto& h) { d = h.coarsest->shifted(); });
  return d;
}

std::size_t CompositeMgpcg::hierarchyBytes() const {
  std::size_t b = 0;
  withPrecision([&](const auto& h) { b = h.bytes(); });
  return b;
}

std::size_t CompositeMgpcg::workspaceBytes(int lanes) const {
  const std::size_t L = std::size_t(compiledWidth(lanes));
  std::vector<std::int64_t> n;
  withPrecision([&](const auto& h) {
    for (const auto& lv : h.level) n.push_back(lv.n);
  });
  std::size_t b = multigrid::PcgBuffers::bytes(std::int32_t(n[0]), L);
  if (L != std::size_t(lanes)) b += 2 * std::size_t(n[0]) * L * 8;
  return b + vectorsBytes(n, L, options_.precision == VcyclePrecision::Single ? 4 : 8);
}

int CompositeMgpcg::paddedWidth(int lanes) { return compiledWidth(lanes); }

std::size_t CompositeMgpcg::estimateBytes(std::int64_t fineNonZeros, const std::vector<CompositeLevelShape>& shapes, int lanes,
                                          const CompositeMgpcgOptions& options) {
  if (shapes.empty()) return 0;
  const CompositeMgpcgOptions o = validated(options);
  const std::size_t sR = o.precision == VcyclePrecision::Single ? 4 : 8;
  const std::size_t L = lanes > 0 ? std::size_t(compiledWidth(lanes)) : 0;
  const double perRow = std::max(27.0, double(fineNonZeros) / double(std::max<std::int64_t>(shapes[0].unknowns, 1)));
  std::vector<std::int64_t> n;
  double held = 0.0, transient = 0.0;
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const double nk = double(shapes[k].unknowns);
    const double nnz = k == 0 ? double(fineNonZeros) : std::min(nk * nk, perRow * nk);
    n.push_back(shapes[k].unknowns);
    const bool last = k + 1 == shapes.size() || shapes[k].unknowns <= o.maxCoarsestUnknowns;
    if (last) {
      held += double(composite::CoarsestSolve::estimateBytes(shapes[k].unknowns, std::int64_t(nnz), o.denseCoarsestBelow));
      break;
    }
    const double nc = double(shapes[k + 1].unknowns), nnzP = double(shapes[k].prolongationNonZeros);
    const double nnzC = std::min(nc * nc, perRow * nc);
    // A_k (level 0 and P_k: borrowed, rounded as read), 1/A_ii, colours, R = P^T
    held += (k == 0 ? nk * 8.0 : nnz * double(4 + sR) + (nk + 1) * 8.0);
    held += nk * double(sR) + 8.0 * nk + nnzP * double(4 + sR) + (nc + 1) * 8.0;
    // Setup peak: the double A_k, P^T, the product and its transpose, two scratch rows per thread
    const double step = (k == 0 ? 0.0 : nnz * 12.0 + nk * 8.0) + nnzP * 12.0 + nc * 8.0 + 2.0 * (nnzC * 12.0 + nc * 8.0) + 2.0 * nc * 12.0 * 2.0;
    transient = std::max(transient, step);
  }
  if (lanes <= 0) return std::size_t(held);
  const double work = double(multigrid::PcgBuffers::bytes(std::int32_t(shapes[0].unknowns), L)) +
                      (L != std::size_t(lanes) ? 2.0 * double(shapes[0].unknowns) * double(L) * 8.0 : 0.0) + double(vectorsBytes(n, L, sR));
  // The setup's transient is gone before a workspace exists (solve makes it).
  return std::size_t(held + std::max(transient, work));
}

std::size_t CompositeMgpcg::estimateBytes(const CompositeHierarchy& h, int lanes, const CompositeMgpcgOptions& options) {
  std::vector<CompositeLevelShape> shapes;
  shapes.push_back({h.matrix.rows, 0});
  for (const CsrMatrix& P : h.prolongation) {
    shapes.back().prolongationNonZeros = std::int64_t(P.value.size());
    shapes.push_back({P.cols, 0});
  }
  return estimateBytes(std::int64_t(h.matrix.value.size()), shapes, lanes, options);
}

CompositeMgpcg::WorkspacePtr CompositeMgpcg::makeWorkspace(int lanes) const {
  if (lanes < 1 || lanes > kMaxLanes)
    throw std::invalid_argument("CompositeMgpcg: lanes must be in [1, " + std::to_string(kMaxLanes) + "], got " + std::to_string(lanes));
  WorkspacePtr ws(new Workspace(hierarchy_.matrix.rows, lanes));
  if (single_) ws->single.allocate(*single_, std::size_t(ws->lanes));
  else ws->dbl.allocate(*double_, std::size_t(ws->lanes));
  return ws;
}

void CompositeMgpcg::checkWorkspace(const Workspace& ws) const {
  const std::size_t n0 = std::size_t(hierarchy_.matrix.rows), L = std::size_t(ws.lanes);
  bool ok = ws.pcg.r.size() == n0 * L;
  auto matches = [&](const auto& h, const auto& v) { return v.level.size() == h.level.size() && v.level[0].b.size() == n0 * L; };
  ok = ok && (single_ ? matches(*single_, ws.single) : matches(*double_, ws.dbl));
  if (!ok) throw std::invalid_argument("CompositeMgpcg: workspace made by another solver");
}

namespace {

// f(lane width constant, V-cycle) for the workspace's width and the solver's precision.
template <class Levels, class Real, class F>
void withVcycle(const Levels& h, const CompositeMgpcgOptions& o, int lanes, VcycleVectors<Real>& buf, F&& f) {
  composite::SmootherParameters sp;
  sp.sweeps = o.sweeps;
  sp.jacobiOmega = o.jacobiOmega;
  sp.sorOmega = o.sorOmega;
  sp.chebyshevRatio = o.chebyshevRatio;
  dispatchLanes(lanes, [&](auto lc) {
    constexpr int L = decltype(lc)::value;
    f(lc, CompositeVcycle<L, Real, Levels>(h, kindOf(o.smoother), sp, buf));
  });
}

}  // namespace

void CompositeMgpcg::applyPreconditioner(const double* r, double* z, Workspace& ws) const {
  checkWorkspace(ws);
  const std::int32_t n0 = hierarchy_.matrix.rows;
  const std::size_t n = std::size_t(n0), L = std::size_t(ws.requested), P = std::size_t(ws.lanes);
  std::vector<double> padded;
  if (L != P) {
    padded.resize(n * P);
    multigrid::copyLaneRows(r, L, padded.data(), P, n);
    r = padded.data();
  }
  auto run = [&](const auto& h, auto& buf) {
    withVcycle(h, options_, ws.lanes, buf, [&](auto, const auto& vcycle) {
      multigrid::roundLanes(r, n0, P, vcycle.input());
      const auto* out = vcycle.apply();
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t l = 0; l < L; ++l) z[i * L + l] = static_cast<double>(out[i * P + l]);
    });
  };
  if (single_) run(*single_, ws.single);
  else run(*double_, ws.dbl);
}

SolveReport CompositeMgpcg::solve(const double* b, double* x, int lanes, const SolveControl& control) const {
  auto ws = makeWorkspace(lanes);
  return solve(b, x, *ws, control);
}

SolveReport CompositeMgpcg::solve(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  checkWorkspace(ws);
  return multigrid::solvePadded(std::size_t(hierarchy_.matrix.rows), ws.lanes, ws.requested, b, x, control,
                                [&](const double* bc, double* xc) { return solveCompiled(bc, xc, ws, control); });
}

SolveReport CompositeMgpcg::solveCompiled(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  const multigrid::PcgSettings settings = multigrid::pcgSettings(options_, control);
  SolveReport report;
  auto run = [&](const auto& h, auto& buf) {
    const composite::CsrOperator A(h.A0, h.diag0.data());
    withVcycle(h, options_, ws.lanes, buf, [&](auto lc, const auto& vcycle) {
      constexpr int L = decltype(lc)::value;
      multigrid::LanePcg<L, composite::CsrOperator, std::decay_t<decltype(vcycle)>> pcg(A, vcycle, ws.pcg, settings);
      report = pcg.solve(b, x, control.initialGuess);
    });
  };
  if (single_) run(*single_, ws.single);
  else run(*double_, ws.dbl);
  return report;
}

}  // namespace cagebake::harmonic
