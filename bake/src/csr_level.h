// One level of the composite multigrid (composite_mgpcg.h): its Galerkin operator A_k in the
// V-cycle's precision Real, 1 / A_ii, the Gauss-Seidel colour classes, and the transfers to the
// next coarser level (P_k and R_k = P_k^T); plus the lane-wise CSR kernels (y = A x, residual,
// restriction, prolongation) the smoothers (csr_smoother.h) and the V-cycle use.
//
// Vectors are #rows x L row-major ([row][lane]), L a compile-time lane width (lane_vector.h).
// Every element is computed by a fixed sequence of IEEE operations (a row's entries in column
// order), so results do not depend on how TBB splits the loops, nor on the other lanes.
#pragma once

#include "csr_matrix.h"
#include "multigrid_level.h"

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace cagebake::harmonic::composite {

using multigrid::forCells;
template <int L, class T>
using Lanes = multigrid::Lanes<L, T>;

// f(i0, i1) over [0, n) in TBB chunks of 256 rows from 1024 rows up (serially below): for the
// Gauss-Seidel colours, whose loops on the 27-point coarse levels are short (n_k / 8 rows) but
// each row costs ~4x a fine one (forCells would run them on one thread below 4096).
template <class F>
void forShortRows(std::int32_t n, F&& f) {
  if (n < 1024) {
    f(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 256), [&](const tbb::blocked_range<std::int32_t>& r) { f(r.begin(), r.end()); });
}

// A CSR matrix whose pattern may be borrowed (level 0's is the caller's) and whose values are
// in T (borrowed too when T is double on level 0).
template <class T>
struct CsrView {
  std::int32_t rows = 0, cols = 0;
  const std::int64_t* rowStart = nullptr;
  const std::int32_t* column = nullptr;
  const T* value = nullptr;
  // Storage when not borrowed.
  std::vector<std::int64_t> ownRowStart;
  std::vector<std::int32_t> ownColumn;
  std::vector<T> ownValue;

  // Set by borrowRounded: the borrowed double values, rounded to T as each is read (value unset).
  const double* wideValue = nullptr;

  std::int64_t nonZeros() const { return rows ? rowStart[rows] : 0; }
  std::size_t ownBytes() const { return ownRowStart.size() * 8 + ownColumn.size() * 4 + ownValue.size() * sizeof(T); }

  // A view of m: the pattern borrowed when borrowPattern (m must outlive the view), else
  // copied; the values borrowed when T is double and borrowPattern, else rounded to T.
  void assign(const CsrMatrix& m, bool borrowPattern) {
    rows = m.rows;
    cols = m.cols;
    if (borrowPattern) {
      rowStart = m.rowStart.data();
      column = m.column.data();
    } else {
      ownRowStart = m.rowStart;
      ownColumn = m.column;
      rowStart = ownRowStart.data();
      column = ownColumn.data();
    }
    if constexpr (std::is_same_v<T, double>) {
      if (borrowPattern) {
        value = m.value.data();
        return;
      }
    }
    wideValue = nullptr;
    ownValue.resize(m.value.size());
    for (std::size_t e = 0; e < m.value.size(); ++e) ownValue[e] = static_cast<T>(m.value[e]);
    value = ownValue.data();
  }
};

// A view of m borrowing its pattern and its double values (m must outlive the view), each value
// rounded to T where a kernel reads it: the same bits as assign's rounded copy, without the copy
// (4 bytes per entry in float; level 0's A and the prolongations, whose dyadic weights are exact
// in float, docs/harmonic.md "Composite solver", Memory).
template <class T>
void borrowRounded(CsrView<T>& v, const CsrMatrix& m) {
  v.assign(m, true);
  if constexpr (!std::is_same_v<T, double>) {
    std::vector<T>().swap(v.ownValue);
    v.value = nullptr;
    v.wideValue = m.value.data();
  }
}

template <class Real>
struct CsrLevel {
  std::int32_t n = 0;
  std::int64_t nonZeros = 0;  // of A_k in the hierarchy (also on the coarsest level, whose A is not kept)
  CsrView<Real> A;
  std::vector<Real> invDiag;  // 1 / A_ii
  double lambdaMax = 0.0;     // Gershgorin's bound on the largest eigenvalue of D^-1 A (Chebyshev, Jacobi)
  // Rows by Gauss-Seidel colour: colour c is [colourStart[c], colourStart[c+1]) of colourRows
  // (multicolour Gauss-Seidel only; no two rows of a colour are coupled).
  std::vector<std::int32_t> colourStart, colourRows;
  // Transfers from / to the next coarser level (empty views on the coarsest level).
  CsrView<Real> prolong;   // n x n_{k+1}
  CsrView<Real> restriction;  // n_{k+1} x n (P^T)

  std::size_t bytes() const {
    return A.ownBytes() + invDiag.size() * sizeof(Real) + (colourStart.size() + colourRows.size()) * 4 + prolong.ownBytes() +
           restriction.ownBytes();
  }
};

// y_i = (M x)_i for the L lanes (M's row i in column order).
template <int L, class T>
inline void csrRow(const CsrView<T>& M, const T* x, std::int32_t i, Lanes<L, T>& y) {
  Lanes<L, T> xj;
  y = Lanes<L, T>{};
  if constexpr (!std::is_same_v<T, double>) {
    if (M.wideValue) {  // borrowRounded: round each double as assign's copy would have
      for (std::int64_t e = M.rowStart[i]; e < M.rowStart[i + 1]; ++e) {
        detail::loadLanes(xj, x + std::size_t(M.column[e]) * L);
        y += static_cast<T>(M.wideValue[e]) * xj;
      }
      return;
    }
  }
  for (std::int64_t e = M.rowStart[i]; e < M.rowStart[i + 1]; ++e) {
    detail::loadLanes(xj, x + std::size_t(M.column[e]) * L);
    y += M.value[e] * xj;
  }
}

// out = b - M x.
template <int L, class T>
void csrResidual(const CsrView<T>& M, const T* x, const T* b, T* out) {
  multigrid::forRowProducts<L, T>(
      M.rows, [&](std::int32_t i, Lanes<L, T>& ax) { csrRow<L>(M, x, i, ax); },
      [&](std::size_t o, const Lanes<L, T>& ax) { multigrid::storeResidual<L>(b, out, o, ax); });
}

// y = M x (the restriction, with M = R).
template <int L, class T>
void csrMultiply(const CsrView<T>& M, const T* x, T* y) {
  multigrid::forRowProducts<L, T>(
      M.rows, [&](std::int32_t i, Lanes<L, T>& yi) { csrRow<L>(M, x, i, yi); },
      [&](std::size_t o, const Lanes<L, T>& yi) { detail::storeLanes(y + o, yi); });
}

// y += M x (the prolonged correction, with M = P).
template <int L, class T>
void csrMultiplyAdd(const CsrView<T>& M, const T* x, T* y) {
  multigrid::forRowProducts<L, T>(
      M.rows, [&](std::int32_t i, Lanes<L, T>& mi) { csrRow<L>(M, x, i, mi); },
      [&](std::size_t o, const Lanes<L, T>& mi) {
        Lanes<L, T> yi;
        detail::loadLanes(yi, y + o);
        yi += mi;
        detail::storeLanes(y + o, yi);
      });
}

// The composite operator A_0 in double, as lane_pcg.h's Operator.
class CsrOperator {
 public:
  CsrOperator(const CsrView<double>& A, const double* diagonal) : A_(&A), diag_(diagonal) {}
  std::int32_t size() const { return A_->rows; }
  double diagonal(std::int32_t i) const { return diag_[i]; }
  template <int L>
  void applyRow(const double* x, std::int32_t i, Lanes<L, double>& ax) const {
    csrRow<L>(*A_, x, i, ax);
  }
  template <int L>
  void residual(const double* x, const double* b, double* out) const {
    csrResidual<L>(*A_, x, b, out);
  }

 private:
  const CsrView<double>* A_;
  const double* diag_;
};

}  // namespace cagebake::harmonic::composite
