// Sparse-matrix building blocks of the composite multigrid (composite_mgpcg.h): validation of a
// CsrMatrix, its transpose, and the Galerkin coarse operator P^T A P.
//
// Determinism: every output entry is a sum taken in an order fixed by the inputs' row and
// column order (never by how TBB splits the rows), so the results are bitwise identical for any
// number of threads.
#pragma once

#include "csr_matrix.h"

#include <cstddef>

namespace cagebake::harmonic {

// Throws std::invalid_argument (naming `what`) unless m is a well-formed CsrMatrix: rows, cols
// >= 0, rowStart of size rows + 1 from 0, non-decreasing, ending at nnz == column.size() ==
// value.size(); every column in [0, cols), strictly increasing within a row; finite values.
void checkCsr(const CsrMatrix& m, const char* what);

// The transpose (cols x rows), rows sorted by column. TBB-parallel, deterministic.
CsrMatrix transposeCsr(const CsrMatrix& m);

// A_c = P^T A P for a square A (n x n) and P (n x m), with Pt = transposeCsr(P) (m x n).
// Entry (I, J) is accumulated over i in row I of Pt (increasing i), j in row i of A (increasing
// j), J in row j of P, in that order; then A_c is symmetrised as (C + C^T) / 2 so that it is
// exactly symmetric whenever A is symmetric up to rounding (the pattern of P^T A P is symmetric
// when A's is). Explicit zeros that the product produces are kept (the pattern depends only on
// the input patterns). Throws std::invalid_argument on mismatched sizes or when A's pattern is
// not symmetric. TBB-parallel over coarse rows, deterministic.
CsrMatrix galerkinProduct(const CsrMatrix& A, const CsrMatrix& P, const CsrMatrix& Pt);

// Bytes of the matrix's arrays.
inline std::size_t csrBytes(const CsrMatrix& m) {
  return m.rowStart.size() * sizeof(m.rowStart[0]) + m.column.size() * sizeof(m.column[0]) + m.value.size() * sizeof(m.value[0]);
}

}  // namespace cagebake::harmonic
