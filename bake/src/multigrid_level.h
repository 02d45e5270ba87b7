// One level of the multigrid hierarchy (docs/harmonic.md "Solver structure"): its cells, its
// 7-point operator A = diag - off x adjacency (zero Dirichlet outside), the V-cycle's
// single-precision copies, the smoother's cell lists and the transfers to the next coarser
// level; plus the row-wise operator kernels both CG (double) and the V-cycle (float) use.
//
// Vectors are #cells x L row-major ([cell][lane]); L is a compile-time lane width. Every kernel
// computes each element by a fixed sequence of IEEE operations, so results do not depend on how
// TBB splits the loops (bitwise identical for any thread count).
#pragma once

#include "lane_vector.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace cagebake::harmonic::multigrid {

// The V-cycle's precision: it only preconditions (CG and its residuals stay double), and half
// the bytes per lane mean twice the lanes per vector instruction and half the memory traffic
// (docs/harmonic.md "Performance").
using VReal = float;

template <int L, class T>
using Lanes = detail::LaneVector<T, L>;

constexpr std::int32_t kSerialBelow = 4096;  // cells; smaller loops run on the calling thread

// f(i0, i1) over [0, n) in TBB chunks (serially below kSerialBelow).
template <class F>
void forCells(std::int32_t n, F&& f) {
  if (n < kSerialBelow) {
    f(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::int32_t>& r) { f(r.begin(), r.end()); });
}

// For every row i of [0, n), in forCells chunks: row(i, v) writes the row's product (A x)_i
// into v, then emit(o, v) uses it at the row's offset o = i * L (residual, product, update).
template <int L, class T, class Row, class Emit>
void forRowProducts(std::int32_t n, Row&& row, Emit&& emit) {
  forCells(n, [&](std::int32_t i0, std::int32_t i1) {
    Lanes<L, T> v;
    for (std::int32_t i = i0; i < i1; ++i) {
      row(i, v);
      emit(std::size_t(i) * L, v);
    }
  });
}

// out = b - v at offset o (one row of a residual; emit of forRowProducts).
template <int L, class T>
inline void storeResidual(const T* b, T* out, std::size_t o, const Lanes<L, T>& v) {
  Lanes<L, T> bi;
  detail::loadLanes(bi, b + o);
  detail::storeLanes(out + o, Lanes<L, T>(bi - v));
}

struct MultigridLevel {
  std::int32_t n = 0;
  std::int32_t dims[3] = {0, 0, 0};
  std::vector<std::int32_t> coord;    // 3n (cleared once the next level is built)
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

// (A x)_i for the L lanes, into ax: T = double for CG (the level's own matrix), T = VReal for
// the V-cycle (its rounded copy).
template <int L, class T>
inline void applyRow(const MultigridLevel& lv, const T* x, std::int32_t i, Lanes<L, T>& ax) {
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
void residual(const MultigridLevel& lv, const T* x, const T* b, T* out) {
  forRowProducts<L, T>(
      lv.n, [&](std::int32_t i, Lanes<L, T>& ax) { applyRow<L>(lv, x, i, ax); },
      [&](std::size_t o, const Lanes<L, T>& ax) { storeResidual<L>(b, out, o, ax); });
}

// A level as the operator of lane_pcg.h (in double): the interface a composite-grid operator
// would implement too.
class LevelOperator {
 public:
  explicit LevelOperator(const MultigridLevel& level) : lv_(level) {}
  std::int32_t size() const { return lv_.n; }
  double diagonal(std::int32_t i) const { return lv_.diag[i]; }
  template <int L>
  void applyRow(const double* x, std::int32_t i, Lanes<L, double>& ax) const {
    multigrid::applyRow<L>(lv_, x, i, ax);
  }
  template <int L>
  void residual(const double* x, const double* b, double* out) const {
    multigrid::residual<L>(lv_, x, b, out);
  }

 private:
  const MultigridLevel& lv_;
};

}  // namespace cagebake::harmonic::multigrid
