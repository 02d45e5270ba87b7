// MGPCG with many right-hand sides (see mgpcg.h and docs/harmonic.md).
#include "cagebake/bake/mgpcg.h"

#include "lane_vector.h"
#include "parallel_buffer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace cagebake::harmonic {

namespace {

constexpr int kMaxLanes = 64;
// The V-cycle runs in single precision: it is only a preconditioner, CG and its residuals stay
// double, and half the bytes per lane mean twice the lanes per vector instruction and half the
// memory traffic (docs/harmonic.md "Performance").
using VReal = Mgpcg::VReal;
constexpr std::int32_t kSerialBelow = 4096;  // cells; smaller loops run on the calling thread

// Trilinear weight of parent k (bit a of k set: the neighbour coarse cell along axis a).
constexpr double kParentWeight[8] = {27.0 / 64, 9.0 / 64, 9.0 / 64, 3.0 / 64, 9.0 / 64, 3.0 / 64, 3.0 / 64, 1.0 / 64};

template <class F>
void forCells(std::int32_t n, F&& f) {
  if (n < kSerialBelow) {
    f(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::int32_t>& r) { f(r.begin(), r.end()); });
}

// Calls f(std::integral_constant<int, L>) for the compiled lane widths (1, 4, 8, 16, 32, 64:
// vector kernels, lane_vector.h); compiledWidth: the smallest of them >= lanes. Workspaces are
// always of a compiled width (other widths are zero-padded to one, see Mgpcg::solve).
constexpr int compiledWidth(int lanes) {
  return lanes <= 1 ? 1 : lanes <= 4 ? 4 : lanes <= 8 ? 8 : lanes <= 16 ? 16 : lanes <= 32 ? 32 : 64;
}
template <class F>
void dispatchLanes(int lanes, F&& f) {
  switch (lanes) {
    case 1: f(std::integral_constant<int, 1>{}); break;
    case 4: f(std::integral_constant<int, 4>{}); break;
    case 8: f(std::integral_constant<int, 8>{}); break;
    case 16: f(std::integral_constant<int, 16>{}); break;
    case 32: f(std::integral_constant<int, 32>{}); break;
    case 64: f(std::integral_constant<int, 64>{}); break;
    default: throw std::logic_error("Mgpcg: no kernel for " + std::to_string(lanes) + " lanes");
  }
}

// Rows of `from` lanes copied into rows of `to` lanes (the first min of the two; zeros after).
void copyRows(const double* src, std::size_t from, double* dst, std::size_t to, std::size_t n) {
  const std::size_t m = std::min(from, to);
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(src + i * from, src + i * from + m, dst + i * to);
    std::fill(dst + i * to + m, dst + (i + 1) * to, 0.0);
  }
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

struct Mgpcg::Level {
  std::int32_t n = 0;
  std::int32_t dims[3] = {0, 0, 0};
  std::vector<std::int32_t> coord;  // 3n
  const std::int32_t* nbr = nullptr;  // 6n (level 0: the system's table)
  const double* diag = nullptr;       // n
  double off = 1.0;                   // A_ij = -off for coupled neighbours
  std::vector<std::int32_t> ownNbr;
  std::vector<double> ownDiag;
  // The V-cycle's copies, in its precision.
  std::vector<VReal> diagV;            // A_ii
  VReal offV = 1;
  std::vector<VReal> wInvDiag;         // omega / A_ii (Jacobi), sorOmega / A_ii (Gauss-Seidel)
  std::vector<std::int32_t> boundary;  // cells with a missing neighbour
  // Cells (and boundary cells) by colour: coordinate sum even (0) or odd (1).
  std::vector<std::int32_t> colour[2], boundaryColour[2];
  // Prolongation from the next coarser level: the 8 trilinear parents (-1: inactive).
  std::vector<std::int32_t> parent;  // 8n (empty on the coarsest level)
  // Restriction from the next finer level, as a gather: children of cell C are the entries
  // [childStart[C], childStart[C+1]) of (fine cell, parent slot k).
  std::vector<std::int64_t> childStart;
  std::vector<std::int32_t> child;
  std::vector<std::uint8_t> childSlot;

  std::size_t bytes() const {
    return coord.size() * 4 + ownNbr.size() * 4 + ownDiag.size() * 8 + (diagV.size() + wInvDiag.size()) * sizeof(VReal) + boundary.size() * 8 +
           std::size_t(n) * 4 + parent.size() * 4 + childStart.size() * 8 + child.size() * 4 + childSlot.size();
  }
};

class Mgpcg::Workspace {
 public:
  struct LevelBuffers {
    detail::Buffer<VReal> b, x0, x1, res, tmp;  // level 0: b is the CG residual, rounded
    VReal* x = nullptr;  // the buffer holding the V-cycle result
  };
  std::vector<double> coarse;  // the coarsest solve's right-hand side and solution, in double
  int lanes = 0;      // the kernels' width (a compiled one)
  int requested = 0;  // the caller's: its b and x are zero-padded to lanes when narrower
  detail::Buffer<double> r, p, q;
  std::vector<double> partial;  // #chunks x lanes
  std::vector<double> rho, rhoNew, alpha, beta, bnorm, rnorm, sums;
  std::vector<char> active;
  std::vector<LevelBuffers> level;
  std::size_t bytes = 0;
};

namespace {

template <int L, class T>
using Lanes = detail::LaneVector<T, L>;

// (A x)_i for the L lanes, into ax: T = double for CG (the level's own matrix), T = VReal for
// the V-cycle (its rounded copy).
template <int L, class T>
inline void applyRow(const Mgpcg::Level& lv, const T* x, std::int32_t i, Lanes<L, T>& ax) {
  T d, off;
  if constexpr (std::is_same_v<T, double>) {
    d = lv.diag[i];
    off = lv.off;
  } else {
    d = lv.diagV[i];
    off = lv.offV;
  }
  const std::int32_t* nb = lv.nbr + std::size_t(i) * 6;
  Lanes<L, T> s = {}, xj;
  detail::loadLanes(ax, x + std::size_t(i) * L);
  ax = d * ax;
  for (int k = 0; k < 6; ++k) {
    const std::int32_t j = nb[k];
    if (j < 0) continue;
    detail::loadLanes(xj, x + std::size_t(j) * L);
    s += xj;
  }
  ax -= off * s;
}

// out = b - A x on every cell of the level: T = double for CG's true residual, T = VReal for the
// V-cycle's.
template <int L, class T>
void residual(const Mgpcg::Level& lv, const T* x, const T* b, T* out) {
  forCells(lv.n, [&](std::int32_t i0, std::int32_t i1) {
    Lanes<L, T> ax, bi;
    for (std::int32_t i = i0; i < i1; ++i) {
      applyRow<L>(lv, x, i, ax);
      const std::size_t o = std::size_t(i) * L;
      detail::loadLanes(bi, b + o);
      detail::storeLanes(out + o, Lanes<L, T>(bi - ax));
    }
  });
}

// Lane-wise helpers for both vector and one-lane (scalar) Lanes, computed as the scalar code
// did: m = std::max(m, sc |v|) (the new value only where m < it), and the conversions between
// precisions. (Out-parameters: see lane_vector.h.)
template <class V>
inline void maxScaledAbsInto(V& m, double sc, const V& v) {
  if constexpr (std::is_arithmetic_v<V>) {
    m = std::max(m, sc * std::abs(v));
  } else {
    const V t = sc * (v < 0 ? -v : v);
    m = m < t ? t : m;
  }
}
template <class From, class To>
inline void convertLanes(const From& f, To& t) {
  if constexpr (std::is_arithmetic_v<From>) t = static_cast<To>(f);
  else t = __builtin_convertvector(f, To);
}

// The boundary cells (a missing neighbour) and the colour classes of a level (needs coord).
void classifyCells(Mgpcg::Level& lv) {
  for (std::int32_t i = 0; i < lv.n; ++i) {
    const std::int32_t* c = &lv.coord[3 * std::size_t(i)];
    const int colour = (c[0] + c[1] + c[2]) & 1;
    lv.colour[colour].push_back(i);
    for (int d = 0; d < 6; ++d)
      if (lv.nbr[6 * std::size_t(i) + d] < 0) {
        lv.boundary.push_back(i);
        lv.boundaryColour[colour].push_back(i);
        break;
      }
  }
}

}  // namespace

Mgpcg::~Mgpcg() = default;

Mgpcg::Mgpcg(const LaplaceSystem& system, const MgpcgOptions& options) : system_(system), options_(options) {
  if (!(options_.tolerance >= 0.0)) throw std::invalid_argument("Mgpcg: negative tolerance");
  if (options_.maxIterations < 0) throw std::invalid_argument("Mgpcg: negative iteration cap");
  if (options_.fullSweeps < 0 || options_.boundarySweeps < 0) throw std::invalid_argument("Mgpcg: negative sweep count");
  if (!(options_.omega > 0.0 && options_.omega < 1.0)) throw std::invalid_argument("Mgpcg: omega must be in (0, 1)");
  if (!(options_.sorOmega > 0.0 && options_.sorOmega < 2.0)) throw std::invalid_argument("Mgpcg: sorOmega must be in (0, 2)");
  if (!(options_.coarseBoundaryWeight >= 0.0)) throw std::invalid_argument("Mgpcg: negative coarse boundary weight");
  options_.maxCoarsestUnknowns = std::max<std::int32_t>(options_.maxCoarsestUnknowns, 1);

  // Level 0: the system itself.
  auto top = std::make_unique<Level>();
  top->n = system.unknownCount;
  top->dims[0] = system.nx;
  top->dims[1] = system.ny;
  top->dims[2] = system.nz;
  top->nbr = system.neighbours.data();
  top->diag = system.diagonal.data();
  top->off = 1.0;
  top->coord.resize(std::size_t(top->n) * 3);
  for (std::int32_t i = 0; i < top->n; ++i)
    system.coordinates(i, top->coord[3 * std::size_t(i)], top->coord[3 * std::size_t(i) + 1], top->coord[3 * std::size_t(i) + 2]);
  levels_.push_back(std::move(top));

  // Coarsen until small.
  while (levels_.back()->n > options_.maxCoarsestUnknowns) {
    Level& f = *levels_.back();
    if (f.dims[0] == 1 && f.dims[1] == 1 && f.dims[2] == 1) break;
    auto c = std::make_unique<Level>();
    for (int a = 0; a < 3; ++a) c->dims[a] = (f.dims[a] + 1) / 2;
    const std::int64_t cdx = c->dims[0], cdy = c->dims[1], cdz = c->dims[2];
    std::vector<std::int32_t> map(std::size_t(cdx * cdy * cdz), -1);
    auto flat = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return x + cdx * (y + cdy * z); };
    for (std::int32_t i = 0; i < f.n; ++i) {
      const std::int32_t* fc = &f.coord[3 * std::size_t(i)];
      map[flat(fc[0] >> 1, fc[1] >> 1, fc[2] >> 1)] = 0;
    }
    for (std::int64_t s = 0; s < std::int64_t(map.size()); ++s) {
      if (map[s] < 0) continue;
      map[s] = c->n++;
      c->coord.push_back(static_cast<std::int32_t>(s % cdx));
      c->coord.push_back(static_cast<std::int32_t>((s / cdx) % cdy));
      c->coord.push_back(static_cast<std::int32_t>(s / (cdx * cdy)));
    }
    auto lookup = [&](std::int64_t x, std::int64_t y, std::int64_t z) -> std::int32_t {
      if (x < 0 || y < 0 || z < 0 || x >= cdx || y >= cdy || z >= cdz) return -1;
      return map[flat(x, y, z)];
    };
    // 7-point stencil, scaled to the coarse spacing, zero Dirichlet outside.
    c->off = f.off * 0.25;
    c->ownNbr.resize(std::size_t(c->n) * 6);
    c->ownDiag.assign(std::size_t(c->n), 6.0 * c->off);
    for (std::int32_t I = 0; I < c->n; ++I) {
      const std::int32_t* cc = &c->coord[3 * std::size_t(I)];
      static constexpr int kStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
      for (int d = 0; d < 6; ++d)
        c->ownNbr[6 * std::size_t(I) + d] = lookup(cc[0] + kStep[d][0], cc[1] + kStep[d][1], cc[2] + kStep[d][2]);
    }
    c->nbr = c->ownNbr.data();
    c->diag = c->ownDiag.data();
    // Trilinear parents of each fine cell and the transposed (gather) lists.
    f.parent.resize(std::size_t(f.n) * 8);
    std::vector<std::int64_t> count(std::size_t(c->n) + 1, 0);
    for (std::int32_t i = 0; i < f.n; ++i) {
      const std::int32_t* fc = &f.coord[3 * std::size_t(i)];
      const int side[3] = {(fc[0] & 1) ? 1 : -1, (fc[1] & 1) ? 1 : -1, (fc[2] & 1) ? 1 : -1};
      for (int k = 0; k < 8; ++k) {
        const std::int32_t P = lookup((fc[0] >> 1) + ((k & 1) ? side[0] : 0), (fc[1] >> 1) + ((k & 2) ? side[1] : 0),
                                      (fc[2] >> 1) + ((k & 4) ? side[2] : 0));
        f.parent[8 * std::size_t(i) + k] = P;
        if (P >= 0) ++count[std::size_t(P) + 1];
      }
    }
    for (std::int32_t I = 0; I < c->n; ++I) count[std::size_t(I) + 1] += count[I];
    c->childStart = count;
    c->child.resize(std::size_t(count.back()));
    c->childSlot.resize(std::size_t(count.back()));
    for (std::int32_t i = 0; i < f.n; ++i)
      for (int k = 0; k < 8; ++k) {
        const std::int32_t P = f.parent[8 * std::size_t(i) + k];
        if (P < 0) continue;
        const std::int64_t at = count[P]++;
        c->child[at] = i;
        c->childSlot[at] = static_cast<std::uint8_t>(k);
      }
    // Boundary terms on the coarse level: E = A_f - (plain 7-point part) is diagonal and >= 0
    // (sum over cuts of 1/theta - 1, then what coarser levels add); the coarse diagonal gets
    // coarseBoundaryWeight x diag(R E P) = sum over children of weight x w_k^2 / 8 x E_child.
    if (options_.coarseBoundaryWeight > 0.0)
      for (std::int32_t I = 0; I < c->n; ++I) {
        double excess = 0.0;
        for (std::int64_t q = c->childStart[I]; q < c->childStart[std::size_t(I) + 1]; ++q) {
          const double w = kParentWeight[c->childSlot[q]];
          excess += w * w * 0.125 * (f.diag[c->child[q]] - 6.0 * f.off);
        }
        c->ownDiag[I] += options_.coarseBoundaryWeight * excess;
      }
    classifyCells(f);
    f.coord.clear();  // not needed below the next level; keep memory down
    f.coord.shrink_to_fit();
    levels_.push_back(std::move(c));
  }
  classifyCells(*levels_.back());
  // Per-level smoother data.
  const double relaxation = options_.smoother == Smoother::Jacobi ? options_.omega : options_.sorOmega;
  for (auto& lp : levels_) {
    Level& lv = *lp;
    lv.wInvDiag.resize(std::size_t(lv.n));
    lv.diagV.resize(std::size_t(lv.n));
    lv.offV = static_cast<VReal>(lv.off);
    for (std::int32_t i = 0; i < lv.n; ++i) {
      lv.wInvDiag[i] = static_cast<VReal>(relaxation / lv.diag[i]);
      lv.diagV[i] = static_cast<VReal>(lv.diag[i]);
    }
  }
  levels_.back()->coord.clear();
  levels_.back()->coord.shrink_to_fit();
  // Dense Cholesky of the coarsest level.
  const Level& cl = *levels_.back();
  const std::size_t nc = std::size_t(cl.n);
  coarseCholesky_.assign(nc * nc, 0.0);
  std::vector<double>& Lm = coarseCholesky_;
  for (std::size_t i = 0; i < nc; ++i) {
    Lm[i * nc + i] = cl.diag[i];
    for (int d = 0; d < 6; ++d) {
      const std::int32_t j = cl.nbr[6 * i + d];
      if (j >= 0) Lm[i * nc + std::size_t(j)] = -cl.off;
    }
  }
  for (std::size_t j = 0; j < nc; ++j) {
    double s = Lm[j * nc + j];
    for (std::size_t k = 0; k < j; ++k) s -= Lm[j * nc + k] * Lm[j * nc + k];
    if (!(s > 0.0)) throw std::logic_error("Mgpcg: coarsest matrix is not positive definite");
    const double ljj = std::sqrt(s);
    Lm[j * nc + j] = ljj;
    for (std::size_t i = j + 1; i < nc; ++i) {
      double t = Lm[i * nc + j];
      for (std::size_t k = 0; k < j; ++k) t -= Lm[i * nc + k] * Lm[j * nc + k];
      Lm[i * nc + j] = t / ljj;
    }
    for (std::size_t i = 0; i < j; ++i) Lm[i * nc + j] = 0.0;  // keep only the lower triangle
  }
}

int Mgpcg::levelCount() const { return static_cast<int>(levels_.size()); }
std::int32_t Mgpcg::levelSize(int level) const { return levels_.at(std::size_t(level))->n; }

std::size_t Mgpcg::hierarchyBytes() const {
  std::size_t b = coarseCholesky_.size() * 8;
  for (const auto& l : levels_) b += l->bytes();
  return b;
}

std::size_t Mgpcg::workspaceBytes(int lanes) const {
  const std::size_t L = std::size_t(compiledWidth(lanes));
  const std::size_t n0 = std::size_t(levels_[0]->n);
  std::size_t b = 3 * n0 * L * 8;                                              // r, p, q
  if (L != std::size_t(lanes)) b += 2 * n0 * L * 8;                            // padded b, x
  b += ((n0 + kReductionChunk - 1) / kReductionChunk) * L * 8;                 // partial sums
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    const std::size_t n = std::size_t(levels_[l]->n);
    const bool last = l + 1 == levels_.size();
    // b x0 [res], and for Jacobi (not in place) [x1 and the boundary sweeps' tmp]
    const bool jacobi = options_.smoother == Smoother::Jacobi && !last;
    const std::size_t vectors = last ? 2 : jacobi ? 4 : 3;
    b += (vectors * n * L + (jacobi ? levels_[l]->boundary.size() * L : 0)) * sizeof(VReal);
    if (last) b += n * L * 8;  // the coarsest solve in double
  }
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
  WorkspacePtr ws(new Workspace);
  ws->requested = lanes;
  ws->lanes = compiledWidth(lanes);
  const std::size_t L = std::size_t(ws->lanes);
  const std::size_t n0 = std::size_t(levels_[0]->n);
  detail::parallelAssign(ws->r, n0 * L, 0.0);
  detail::parallelAssign(ws->p, n0 * L, 0.0);
  detail::parallelAssign(ws->q, n0 * L, 0.0);
  ws->partial.assign(((n0 + kReductionChunk - 1) / kReductionChunk) * L, 0.0);
  for (auto* v : {&ws->rho, &ws->rhoNew, &ws->alpha, &ws->beta, &ws->bnorm, &ws->rnorm, &ws->sums}) v->assign(L, 0.0);
  ws->active.assign(L, 0);
  ws->level.resize(levels_.size());
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    const std::size_t n = std::size_t(levels_[l]->n);
    const bool last = l + 1 == levels_.size();
    auto& lb = ws->level[l];
    detail::parallelAssign(lb.b, n * L, VReal(0));
    detail::parallelAssign(lb.x0, n * L, VReal(0));
    if (!last) {
      detail::parallelAssign(lb.res, n * L, VReal(0));
      if (options_.smoother == Smoother::Jacobi) {  // Gauss-Seidel works in place
        detail::parallelAssign(lb.x1, n * L, VReal(0));
        detail::parallelAssign(lb.tmp, levels_[l]->boundary.size() * L, VReal(0));
      }
    } else {
      ws->coarse.assign(n * L, 0.0);
    }
  }
  ws->bytes = workspaceBytes(lanes);
  return ws;
}

// ---------------------------------------------------------------------------------------------
// V-cycle

void Mgpcg::vcycle(int li, const VReal* b, Workspace& ws) const {
  const Level& lv = *levels_[std::size_t(li)];
  auto& lb = ws.level[std::size_t(li)];
  const int lanes = ws.lanes;
  const std::int32_t n = lv.n;

  if (li + 1 == levelCount()) {  // exact dense solve: L L^T x = b
    const std::size_t nc = std::size_t(n);
    const double* Lm = coarseCholesky_.data();
    double* x = ws.coarse.data();
    const std::size_t L = std::size_t(lanes);
    for (std::size_t i = 0; i < nc; ++i) {
      double* xi = x + i * L;
      for (std::size_t l = 0; l < L; ++l) xi[l] = static_cast<double>(b[i * L + l]);
      for (std::size_t j = 0; j < i; ++j) {
        const double a = Lm[i * nc + j];
        if (a == 0.0) continue;
        const double* xj = x + j * L;
        for (std::size_t l = 0; l < L; ++l) xi[l] -= a * xj[l];
      }
      const double inv = 1.0 / Lm[i * nc + i];
      for (std::size_t l = 0; l < L; ++l) xi[l] *= inv;
    }
    for (std::size_t ii = nc; ii-- > 0;) {
      double* xi = x + ii * L;
      for (std::size_t j = ii + 1; j < nc; ++j) {
        const double a = Lm[j * nc + ii];
        if (a == 0.0) continue;
        const double* xj = x + j * L;
        for (std::size_t l = 0; l < L; ++l) xi[l] -= a * xj[l];
      }
      const double inv = 1.0 / Lm[ii * nc + ii];
      for (std::size_t l = 0; l < L; ++l) xi[l] *= inv;
    }
    for (std::size_t e = 0; e < nc * L; ++e) lb.x0[e] = static_cast<VReal>(x[e]);
    lb.x = lb.x0.data();
    return;
  }

  VReal* cur = lb.x0.data();
  VReal* other = lb.x1.data();

  dispatchLanes(lanes, [&](auto lc) {
    constexpr int L = decltype(lc)::value;
    using V = Lanes<L, VReal>;
    // Full damped-Jacobi sweep: out = x + w D^-1 (b - A x).
    auto sweep = [&](const VReal* x, VReal* out) {
      forCells(n, [&](std::int32_t i0, std::int32_t i1) {
        V ax, xi, bi;
        for (std::int32_t i = i0; i < i1; ++i) {
          applyRow<L>(lv, x, i, ax);
          const VReal w = lv.wInvDiag[i];
          const std::size_t o = std::size_t(i) * L;
          detail::loadLanes(xi, x + o);
          detail::loadLanes(bi, b + o);
          xi += w * (bi - ax);
          detail::storeLanes(out + o, xi);
        }
      });
    };
    auto boundarySweep = [&](VReal* x) {
      const std::int32_t nb = static_cast<std::int32_t>(lv.boundary.size());
      VReal* tmp = lb.tmp.data();
      forCells(nb, [&](std::int32_t k0, std::int32_t k1) {
        V ax, bi;
        for (std::int32_t k = k0; k < k1; ++k) {
          const std::int32_t i = lv.boundary[k];
          applyRow<L>(lv, x, i, ax);
          const VReal w = lv.wInvDiag[i];
          detail::loadLanes(bi, b + std::size_t(i) * L);
          detail::storeLanes(tmp + std::size_t(k) * L, V(w * (bi - ax)));
        }
      });
      forCells(nb, [&](std::int32_t k0, std::int32_t k1) {
        V xi, t;
        for (std::int32_t k = k0; k < k1; ++k) {
          const std::size_t o = std::size_t(lv.boundary[k]) * L;
          detail::loadLanes(xi, x + o);
          detail::loadLanes(t, tmp + std::size_t(k) * L);
          xi += t;
          detail::storeLanes(x + o, xi);
        }
      });
    };

    // (Over-relaxed) Gauss-Seidel on one colour, in place: its cells' neighbours all have the
    // other colour.
    auto halfSweep = [&](const std::vector<std::int32_t>& cells, VReal* x) {
      forCells(static_cast<std::int32_t>(cells.size()), [&](std::int32_t k0, std::int32_t k1) {
        V ax, xi, bi;
        for (std::int32_t k = k0; k < k1; ++k) {
          const std::int32_t i = cells[std::size_t(k)];
          applyRow<L>(lv, x, i, ax);
          const VReal w = lv.wInvDiag[i];
          const std::size_t o = std::size_t(i) * L;
          detail::loadLanes(xi, x + o);
          detail::loadLanes(bi, b + o);
          xi += w * (bi - ax);
          detail::storeLanes(x + o, xi);
        }
      });
    };
    // x = w D^-1 b on the given cells (w = 0: zero).
    auto scaledCopy = [&](const std::int32_t* cells, std::int32_t count, bool zero) {
      forCells(count, [&](std::int32_t k0, std::int32_t k1) {
        V bi;
        for (std::int32_t k = k0; k < k1; ++k) {
          const std::int32_t i = cells ? cells[k] : k;
          const VReal w = zero ? VReal(0) : lv.wInvDiag[i];
          const std::size_t o = std::size_t(i) * L;
          detail::loadLanes(bi, b + o);
          detail::storeLanes(cur + o, V(w * bi));
        }
      });
    };
    const bool gaussSeidel = options_.smoother == Smoother::RedBlackGaussSeidel;

    // Pre-smoothing from x = 0.
    if (gaussSeidel && options_.fullSweeps > 0) {
      // The first colour's first half sweep sees only zeros: x = w D^-1 b there, 0 elsewhere.
      for (int c = 0; c < 2; ++c) scaledCopy(lv.colour[c].data(), static_cast<std::int32_t>(lv.colour[c].size()), c != 0);
      halfSweep(lv.colour[1], cur);
      for (int s = 1; s < options_.fullSweeps; ++s) {
        halfSweep(lv.colour[0], cur);
        halfSweep(lv.colour[1], cur);
      }
    } else if (gaussSeidel) {
      std::fill(cur, cur + std::size_t(n) * L, VReal(0));
    } else if (options_.fullSweeps > 0) {
      scaledCopy(nullptr, n, false);
      for (int s = 1; s < options_.fullSweeps; ++s) {
        sweep(cur, other);
        std::swap(cur, other);
      }
    } else {
      std::fill(cur, cur + std::size_t(n) * L, VReal(0));
    }
    // The extra sweeps over the boundary cells; reversed: the colours in the opposite order.
    auto boundarySweeps = [&](bool reversed) {
      for (int s = 0; s < options_.boundarySweeps; ++s) {
        if (gaussSeidel) {
          halfSweep(lv.boundaryColour[reversed ? 1 : 0], cur);
          halfSweep(lv.boundaryColour[reversed ? 0 : 1], cur);
        } else {
          boundarySweep(cur);
        }
      }
    };
    boundarySweeps(false);

    // Residual, restriction.
    VReal* res = lb.res.data();
    residual<L>(lv, cur, b, res);
    const Level& cv = *levels_[std::size_t(li) + 1];
    auto& cb = ws.level[std::size_t(li) + 1];
    VReal* bc = cb.b.data();
    forCells(cv.n, [&](std::int32_t I0, std::int32_t I1) {
      V ri;
      for (std::int32_t I = I0; I < I1; ++I) {
        V acc = {};
        for (std::int64_t e = cv.childStart[I]; e < cv.childStart[std::size_t(I) + 1]; ++e) {
          const VReal w = kParentWeight[cv.childSlot[e]] * 0.125;
          detail::loadLanes(ri, res + std::size_t(cv.child[e]) * L);
          acc += w * ri;
        }
        detail::storeLanes(bc + std::size_t(I) * L, acc);
      }
    });

    vcycle(li + 1, bc, ws);

    // Prolongation.
    const VReal* xc = cb.x;
    forCells(n, [&](std::int32_t i0, std::int32_t i1) {
      V xp, xi;
      for (std::int32_t i = i0; i < i1; ++i) {
        V acc = {};
        for (int k = 0; k < 8; ++k) {
          const std::int32_t P = lv.parent[8 * std::size_t(i) + k];
          if (P < 0) continue;
          const VReal w = kParentWeight[k];
          detail::loadLanes(xp, xc + std::size_t(P) * L);
          acc += w * xp;
        }
        detail::loadLanes(xi, cur + std::size_t(i) * L);
        xi += acc;
        detail::storeLanes(cur + std::size_t(i) * L, xi);
      }
    });

    // Post-smoothing: the pre-smoothing steps in reverse order (the adjoint).
    boundarySweeps(true);
    for (int s = 0; s < options_.fullSweeps; ++s) {
      if (gaussSeidel) {
        halfSweep(lv.colour[1], cur);
        halfSweep(lv.colour[0], cur);
      } else {
        sweep(cur, other);
        std::swap(cur, other);
      }
    }
  });
  lb.x = cur;
}

// A workspace from makeWorkspace of a solver with this hierarchy and smoother (Gauss-Seidel
// ones lack the Jacobi buffers): anything else is a caller's bug, refused before any write.
void Mgpcg::checkWorkspace(const Workspace& ws) const {
  const std::size_t n0 = std::size_t(levels_[0]->n), L = std::size_t(ws.lanes);
  bool ok = ws.level.size() == levels_.size() && ws.r.size() == n0 * L && ws.level[0].b.size() == n0 * L;
  if (ok && options_.smoother == Smoother::Jacobi && levels_.size() > 1) ok = ws.level[0].x1.size() == n0 * L;
  if (!ok) throw std::invalid_argument("Mgpcg: workspace made by another solver");
}

VReal* Mgpcg::roundResidual(const double* r, Workspace& ws) const {
  VReal* b = ws.level[0].b.data();
  const std::size_t L = std::size_t(ws.lanes);
  forCells(levels_[0]->n, [&](std::int32_t i0, std::int32_t i1) {
    for (std::size_t e = std::size_t(i0) * L; e < std::size_t(i1) * L; ++e) b[e] = static_cast<VReal>(r[e]);
  });
  return b;
}

const VReal* Mgpcg::precondition(const double* r, Workspace& ws) const {
  vcycle(0, roundResidual(r, ws), ws);
  return ws.level[0].x;
}

void Mgpcg::applyPreconditioner(const double* r, double* z, Workspace& ws) const {
  checkWorkspace(ws);
  const std::size_t n = std::size_t(levels_[0]->n), L = std::size_t(ws.requested), P = std::size_t(ws.lanes);
  std::vector<double> padded;
  if (L != P) {
    padded.resize(n * P);
    copyRows(r, L, padded.data(), P, n);
    r = padded.data();
  }
  const VReal* out = precondition(r, ws);
  for (std::size_t i = 0; i < n; ++i) std::copy(out + i * P, out + i * P + L, z + i * L);
}

// ---------------------------------------------------------------------------------------------
// CG

SolveReport Mgpcg::solve(const double* b, double* x, int lanes, const SolveControl& control) const {
  auto ws = makeWorkspace(lanes);
  return solve(b, x, *ws, control);
}

SolveReport Mgpcg::solve(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  checkWorkspace(ws);
  if (ws.requested == ws.lanes) return solveCompiled(b, x, ws, control);
  // A width without a kernel runs zero-padded to the next compiled one: the padding lanes have
  // b = 0, so they take no iterations and leave the others' arithmetic alone.
  const std::size_t n = std::size_t(levels_[0]->n), L = std::size_t(ws.requested), P = std::size_t(ws.lanes);
  std::vector<double> bp(n * P), xp(n * P, 0.0);
  copyRows(b, L, bp.data(), P, n);
  if (control.initialGuess) copyRows(x, L, xp.data(), P, n);
  SolveReport report = solveCompiled(bp.data(), xp.data(), ws, control);
  copyRows(xp.data(), P, x, L, n);
  report.lanes.resize(L);
  return report;
}

SolveReport Mgpcg::solveCompiled(const double* b, double* x, Workspace& ws, const SolveControl& control) const {
  const int lanes = ws.lanes;
  const Level& lv = *levels_[0];
  const std::int32_t n = lv.n;
  const std::int32_t chunks = (n + kReductionChunk - 1) / kReductionChunk;
  SolveReport report;
  report.lanes.assign(std::size_t(lanes), LaneReport{});
  if (n == 0) {
    for (auto& l : report.lanes) l.converged = true;
    return report;
  }

  double* r = ws.r.data();
  double* p = ws.p.data();
  double* q = ws.q.data();
  double* partial = ws.partial.data();
  const double tol = options_.tolerance * control.toleranceScale;

  dispatchLanes(lanes, [&](auto lc) {
    constexpr int L = decltype(lc)::value;
    using D = Lanes<L, double>;
    using F = Lanes<L, VReal>;
    auto chunkLoop = [&](auto&& body) {
      if (chunks == 1) {
        body(0);
        return;
      }
      tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, chunks, 1), [&](const tbb::blocked_range<std::int32_t>& rg) {
        for (std::int32_t c = rg.begin(); c < rg.end(); ++c) body(c);
      });
    };
    // Per-lane sum (or max) of the chunk partials, in chunk order.
    auto combine = [&](double* out, bool isMax) {
      for (int l = 0; l < L; ++l) out[l] = 0.0;
      for (std::int32_t c = 0; c < chunks; ++c)
        for (int l = 0; l < L; ++l) {
          const double v = partial[std::size_t(c) * L + l];
          out[l] = isMax ? std::max(out[l], v) : out[l] + v;
        }
    };
    auto chunkRange = [&](std::int32_t c, std::int32_t& i0, std::int32_t& i1) {
      i0 = c * kReductionChunk;
      i1 = std::min(n, i0 + kReductionChunk);
    };
    const bool scaled = options_.norm == StoppingNorm::DiagonalScaled;
    // max |S v| per lane (S = D^-1 or I).
    auto infNorm = [&](const double* v, double* out, bool useScale) {
      chunkLoop([&](std::int32_t c) {
        std::int32_t i0, i1;
        chunkRange(c, i0, i1);
        D m = {}, vi;
        for (std::int32_t i = i0; i < i1; ++i) {
          const double sc = useScale ? 1.0 / lv.diag[i] : 1.0;
          detail::loadLanes(vi, v + std::size_t(i) * L);
          maxScaledAbsInto(m, sc, vi);
        }
        detail::storeLanes(partial + std::size_t(c) * L, m);
      });
      combine(out, true);
    };

    // r = b - A x, in double.
    auto trueResidual = [&]() { residual<L>(lv, static_cast<const double*>(x), b, r); };

    // x = 0, r = b (or r = b - A x from the guess); rounded holds r in the V-cycle's precision
    // (kept up to date by the x/r update below, so the preconditioner needs no pass of its own).
    if (control.initialGuess) {
      trueResidual();
    } else {
      std::fill(x, x + std::size_t(n) * L, 0.0);
      std::copy(b, b + std::size_t(n) * L, r);
    }
    VReal* rounded = roundResidual(r, ws);
    infNorm(b, ws.bnorm.data(), scaled);
    int activeCount = 0;
    for (int l = 0; l < L; ++l) {
      ws.active[l] = ws.bnorm[l] > 0.0;
      activeCount += ws.active[l];
      ws.rho[l] = 0.0;
      if (!ws.active[l]) report.lanes[l].converged = true;
    }
    if (control.initialGuess) {  // lanes the guess already solves take no iteration
      infNorm(r, ws.rnorm.data(), scaled);
      for (int l = 0; l < L; ++l)
        if (ws.active[l] && ws.rnorm[l] <= tol * ws.bnorm[l]) {
          ws.active[l] = 0;
          --activeCount;
        }
    }

    for (int it = 1; it <= options_.maxIterations && activeCount > 0; ++it) {
      report.iterations = it;
      // z = M^-1 r, rho = r.z
      vcycle(0, rounded, ws);
      const VReal* z = ws.level[0].x;
      chunkLoop([&](std::int32_t c) {
        std::int32_t i0, i1;
        chunkRange(c, i0, i1);
        D s = {}, ri, zi;
        F zf;
        for (std::int32_t i = i0; i < i1; ++i) {
          detail::loadLanes(ri, r + std::size_t(i) * L);
          detail::loadLanes(zf, z + std::size_t(i) * L);
          convertLanes(zf, zi);
          s += ri * zi;
        }
        detail::storeLanes(partial + std::size_t(c) * L, s);
      });
      combine(ws.rhoNew.data(), false);
      for (int l = 0; l < L; ++l) {
        ws.beta[l] = (it > 1 && ws.active[l]) ? ws.rhoNew[l] / ws.rho[l] : 0.0;
        if (ws.active[l] && !(ws.rhoNew[l] > 0.0)) {
          ws.active[l] = 0;
          --activeCount;
          report.lanes[l].breakdown = true;
        }
      }
      // p = z + beta p
      D beta;
      detail::loadLanes(beta, ws.beta.data());
      forCells(n, [&](std::int32_t i0, std::int32_t i1) {
        D pi, zi;
        F zf;
        for (std::int32_t i = i0; i < i1; ++i) {
          const std::size_t o = std::size_t(i) * L;
          detail::loadLanes(zf, z + o);
          detail::loadLanes(pi, p + o);
          convertLanes(zf, zi);
          detail::storeLanes(p + o, D(zi + beta * pi));
        }
      });
      // q = A p, p.q
      chunkLoop([&](std::int32_t c) {
        std::int32_t i0, i1;
        chunkRange(c, i0, i1);
        D s = {}, ap, pi;
        for (std::int32_t i = i0; i < i1; ++i) {
          applyRow<L>(lv, p, i, ap);
          const std::size_t o = std::size_t(i) * L;
          detail::storeLanes(q + o, ap);
          detail::loadLanes(pi, p + o);
          s += pi * ap;
        }
        detail::storeLanes(partial + std::size_t(c) * L, s);
      });
      combine(ws.sums.data(), false);
      for (int l = 0; l < L; ++l) {
        ws.alpha[l] = 0.0;
        if (!ws.active[l]) continue;
        if (!(ws.sums[l] > 0.0)) {
          ws.active[l] = 0;
          --activeCount;
          report.lanes[l].breakdown = true;
          continue;
        }
        ws.alpha[l] = ws.rhoNew[l] / ws.sums[l];
        ws.rho[l] = ws.rhoNew[l];
      }
      // x += alpha p, r -= alpha q, max |r|, r rounded for the next preconditioning
      D alpha;
      detail::loadLanes(alpha, ws.alpha.data());
      chunkLoop([&](std::int32_t c) {
        std::int32_t i0, i1;
        chunkRange(c, i0, i1);
        D m = {}, xi, pi, ri, qi;
        F rf;
        for (std::int32_t i = i0; i < i1; ++i) {
          const std::size_t o = std::size_t(i) * L;
          const double sc = scaled ? 1.0 / lv.diag[i] : 1.0;
          detail::loadLanes(xi, x + o);
          detail::loadLanes(pi, p + o);
          detail::loadLanes(ri, r + o);
          detail::loadLanes(qi, q + o);
          xi += alpha * pi;
          ri -= alpha * qi;
          detail::storeLanes(x + o, xi);
          detail::storeLanes(r + o, ri);
          convertLanes(ri, rf);
          detail::storeLanes(rounded + o, rf);
          maxScaledAbsInto(m, sc, ri);
        }
        detail::storeLanes(partial + std::size_t(c) * L, m);
      });
      combine(ws.rnorm.data(), true);
      for (int l = 0; l < L; ++l) {
        if (!ws.active[l]) continue;
        report.lanes[l].iterations = it;
        if (ws.rnorm[l] <= tol * ws.bnorm[l]) {
          ws.active[l] = 0;
          --activeCount;
        }
      }
    }

    // The true residual, for the report.
    trueResidual();
    infNorm(r, ws.sums.data(), false);
    if (scaled) infNorm(r, ws.rnorm.data(), true);
    else std::copy(ws.sums.begin(), ws.sums.end(), ws.rnorm.begin());
    for (int l = 0; l < L; ++l) {
      LaneReport& lr = report.lanes[l];
      lr.residualAbsolute = ws.sums[l];
      if (ws.bnorm[l] > 0.0) {
        lr.residual = ws.rnorm[l] / ws.bnorm[l];
        lr.converged = !lr.breakdown && lr.residual <= tol;
      } else {
        lr.residual = 0.0;
        lr.converged = true;
      }
    }
  });
  return report;
}

}  // namespace cagebake::harmonic
