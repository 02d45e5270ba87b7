// Transpose and Galerkin product of CSR matrices (galerkin_product.h).
#include "galerkin_product.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cagebake::harmonic {

namespace {

[[noreturn]] void bad(const char* what, const std::string& why) {
  throw std::invalid_argument(std::string(what) + ": " + why);
}

// Per-thread scratch of the product: the columns J of the current coarse row (marker[J] == row
// when J was seen) and their sums.
struct RowScratch {
  std::vector<std::int32_t> marker;
  std::vector<std::int32_t> columns;
  std::vector<double> sum;
  explicit RowScratch(std::int32_t m) : marker(std::size_t(m), -1), sum(std::size_t(m), 0.0) {}
};

// f(J, weight) for every product term of coarse row I, in the documented order.
template <class F>
void forRowTerms(const CsrMatrix& A, const CsrMatrix& P, const CsrMatrix& Pt, std::int32_t I, F&& f) {
  for (std::int64_t a = Pt.rowStart[I]; a < Pt.rowStart[I + 1]; ++a) {
    const std::int32_t i = Pt.column[a];
    const double pi = Pt.value[a];
    for (std::int64_t b = A.rowStart[i]; b < A.rowStart[i + 1]; ++b) {
      const std::int32_t j = A.column[b];
      const double w = pi * A.value[b];
      for (std::int64_t c = P.rowStart[j]; c < P.rowStart[j + 1]; ++c) f(P.column[c], w * P.value[c]);
    }
  }
}

template <class F>
void forRows(std::int32_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 64), [&](const tbb::blocked_range<std::int32_t>& r) {
    for (std::int32_t I = r.begin(); I < r.end(); ++I) f(I);
  });
}

}  // namespace

void checkCsr(const CsrMatrix& m, const char* what) {
  if (m.rows < 0 || m.cols < 0) bad(what, "negative size");
  if (m.rowStart.size() != std::size_t(m.rows) + 1 || m.rowStart[0] != 0) bad(what, "rowStart must have rows + 1 entries from 0");
  const std::int64_t nnz = m.rowStart.back();
  if (nnz < 0 || std::size_t(nnz) != m.column.size() || m.column.size() != m.value.size())
    bad(what, "rowStart, column and value disagree on the number of entries");
  for (std::int32_t r = 0; r < m.rows; ++r) {
    if (m.rowStart[r + 1] < m.rowStart[r]) bad(what, "rowStart decreases at row " + std::to_string(r));
    for (std::int64_t e = m.rowStart[r]; e < m.rowStart[r + 1]; ++e) {
      const std::int32_t c = m.column[e];
      if (c < 0 || c >= m.cols) bad(what, "column " + std::to_string(c) + " out of range in row " + std::to_string(r));
      if (e > m.rowStart[r] && c <= m.column[e - 1]) bad(what, "columns not strictly increasing in row " + std::to_string(r));
      if (!std::isfinite(m.value[e])) bad(what, "non-finite value in row " + std::to_string(r));
    }
  }
}

CsrMatrix transposeCsr(const CsrMatrix& m) {
  // Serial counting sort: O(nnz), and the entries of each output row come out in increasing
  // input-row order, i.e. sorted by column.
  CsrMatrix t;
  t.rows = m.cols;
  t.cols = m.rows;
  t.rowStart.assign(std::size_t(t.rows) + 1, 0);
  for (std::int32_t c : m.column) ++t.rowStart[std::size_t(c) + 1];
  for (std::int32_t r = 0; r < t.rows; ++r) t.rowStart[r + 1] += t.rowStart[r];
  t.column.resize(m.column.size());
  t.value.resize(m.value.size());
  std::vector<std::int64_t> next(t.rowStart.begin(), t.rowStart.end() - 1);
  for (std::int32_t r = 0; r < m.rows; ++r)
    for (std::int64_t e = m.rowStart[r]; e < m.rowStart[r + 1]; ++e) {
      const std::int64_t o = next[std::size_t(m.column[e])]++;
      t.column[o] = r;
      t.value[o] = m.value[e];
    }
  return t;
}

CsrMatrix galerkinProduct(const CsrMatrix& A, const CsrMatrix& P, const CsrMatrix& Pt) {
  if (A.rows != A.cols || P.rows != A.rows || Pt.rows != P.cols || Pt.cols != P.rows)
    throw std::invalid_argument("galerkinProduct: sizes of A, P and P^T do not match");
  const std::int32_t m = P.cols;
  CsrMatrix C;
  C.rows = C.cols = m;
  C.rowStart.assign(std::size_t(m) + 1, 0);
  // Pass 1: the pattern's row lengths.
  {
    tbb::enumerable_thread_specific<RowScratch> scratch([m] { return RowScratch(m); });
    forRows(m, [&](std::int32_t I) {
      RowScratch& s = scratch.local();
      std::int64_t count = 0;
      forRowTerms(A, P, Pt, I, [&](std::int32_t J, double) {
        if (s.marker[J] != I) {
          s.marker[J] = I;
          ++count;
        }
      });
      C.rowStart[std::size_t(I) + 1] = count;
    });
  }
  for (std::int32_t I = 0; I < m; ++I) C.rowStart[I + 1] += C.rowStart[I];
  C.column.resize(std::size_t(C.rowStart.back()));
  C.value.resize(std::size_t(C.rowStart.back()));
  // Pass 2: the sums, each in the fixed term order, then the row sorted by column.
  {
    tbb::enumerable_thread_specific<RowScratch> scratch([m] { return RowScratch(m); });
    forRows(m, [&](std::int32_t I) {
      RowScratch& s = scratch.local();
      s.columns.clear();
      forRowTerms(A, P, Pt, I, [&](std::int32_t J, double w) {
        if (s.marker[J] != I) {
          s.marker[J] = I;
          s.columns.push_back(J);
          s.sum[J] = w;
        } else {
          s.sum[J] += w;
        }
      });
      std::sort(s.columns.begin(), s.columns.end());
      std::int64_t o = C.rowStart[I];
      for (std::int32_t J : s.columns) {
        C.column[o] = J;
        C.value[o++] = s.sum[J];
      }
    });
  }
  // Exact symmetry: average with the transpose (same pattern when A's pattern is symmetric).
  const CsrMatrix Ct = transposeCsr(C);
  if (Ct.rowStart != C.rowStart || Ct.column != C.column)
    throw std::invalid_argument("galerkinProduct: the operator's sparsity pattern is not symmetric");
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, C.value.size(), 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t e = r.begin(); e < r.end(); ++e) C.value[e] = 0.5 * (C.value[e] + Ct.value[e]);
  });
  return C;
}

}  // namespace cagebake::harmonic
