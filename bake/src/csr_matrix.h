// The sparse-matrix interface between the adaptive layout/operator (composite_system.h,
// composite_prolongation.h) and the composite MGPCG (docs/harmonic.md "Adaptive levels").
// Shared definition (coord/adaptive_design.md): change only by adding members.
#pragma once

#include <cstdint>
#include <vector>

namespace cagebake::harmonic {
// Square or rectangular sparse matrix, CSR, rows sorted by column, no duplicate columns.
struct CsrMatrix {
  std::int32_t rows = 0, cols = 0;
  std::vector<std::int64_t> rowStart{0};  // rows + 1
  std::vector<std::int32_t> column;       // nnz
  std::vector<double> value;              // nnz
};
// The composite multigrid hierarchy's geometry: prolongation[k] maps MG level k+1's unknowns to MG
// level k's (rows = unknowns of level k, cols = unknowns of level k+1), k = 0 the composite grid.
struct CompositeHierarchy {
  CsrMatrix matrix;                        // the composite operator on MG level 0 (SPD)
  std::vector<CsrMatrix> prolongation;     // trilinear interpolation, nested spaces
};
}  // namespace cagebake::harmonic
