// The discrete Laplace system of harmonic coordinates (methods.md section 1, docs/harmonic.md):
// symmetric second-order Dirichlet boundaries on a regular grid (Gibou, Fedkiw, Cheng & Kang,
// JCP 2002). Pure C++ on flat arrays; knows nothing about OpenVDB or meshes.
//
// Index space. A regular grid of nx x ny x nz samples (voxel centres), unit spacing. Sample
// (x, y, z) has the flat index s = x + nx * (y + ny * z) (int64). Directions d = 0..5 are
// -x, +x, -y, +y, -z, +z; the opposite of d is d ^ 1. A neighbour beyond the grid counts as an
// Outside sample.
//
// Equation of an Unknown sample i, over its 6 axis neighbours j:
//   sum_{j uncut} (u_i - u_j) + sum_{cut} (u_i - g)/theta = 0,
// where a neighbour segment is "cut" when it crosses the boundary at the fraction theta of the
// way from x_i to x_j (the first crossing), with boundary value g there. A Dirichlet neighbour
// (a known value g_j at the sample itself) is an uncut neighbour whose value moves to the
// right-hand side. So
//   A_ii = (#uncut neighbours, Unknown or Dirichlet) + sum_cut 1/theta,
//   A_ij = -1 for uncut Unknown neighbours j (0 otherwise),
//   b_i  = sum_cut g/theta + sum_{Dirichlet neighbours} g_j.
// A is a symmetric M-matrix: symmetric because coupling is decided per segment (both ends must
// agree that it is uncut, checked), positive diagonal, non-positive off-diagonals, weakly
// diagonally dominant and strictly so in every row with a cut or Dirichlet neighbour; every
// connected component of the unknowns has such a row (a finite component has a non-Unknown
// neighbour, which must be Dirichlet or cut), so A is irreducibly diagonally dominant on each
// component, hence nonsingular, positive definite, with A^-1 >= 0 elementwise. Consequences:
// boundary data in [0, 1] gives u in [0, 1]; data summing to 1 gives solutions summing to 1; a
// linear function's ghost values are exact, so linear functions are reproduced exactly.
//
// Tiny theta. A row with theta -> 0 is badly scaled (1/theta). Before indexing, every Unknown
// sample whose smallest cut theta is < tinyTheta (default 1e-3) becomes a Dirichlet sample with
// the value g of that cut (error O(theta h)); its own cuts are dropped and its neighbours see
// it as a known value, which keeps A symmetric.
//
// Boundary values. Cuts and Dirichlet samples do not carry values directly: they name a row of
// a BoundaryValues table (one row per crossing point or Dirichlet value, one column per
// right-hand side, e.g. per cage vertex). The table is sparse (CSR) because a hat-function row
// has at most 3 non-zeros; a dense table is the special case with every column stored. The
// system stores b_i as the "boundary terms" sum_t weight_t * g(row_t) per unknown, so the
// right-hand side of any block of columns (lanes) is assembled in one pass (assembleRhs).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cagebake/grids/sample_index.h"

namespace cagebake::harmonic {

enum class SampleClass : std::uint8_t { Outside = 0, Unknown = 1, Dirichlet = 2 };

// Direction d of a neighbour: 0 -x, 1 +x, 2 -y, 3 +y, 4 -z, 5 +z.
constexpr int kDirections = 6;

// One boundary crossing on the segment from Unknown sample `sample` to its neighbour in
// `direction`. theta in [0, 1]: fraction of the segment from the sample to the first crossing
// (0 only reaches the tiny-theta rule). valueRow: the row of BoundaryValues holding g there.
// Several cuts for the same (sample, direction): the smallest theta wins. Cuts whose sample is
// not Unknown (Outside or Dirichlet samples, e.g. the exterior side of a crossing) are ignored
// and counted in LaplaceSystem::ignoredCuts.
struct Cut {
  std::int64_t sample;
  std::int32_t direction;
  double theta;
  std::int32_t valueRow;
};

// The value of a Dirichlet sample: a row of BoundaryValues. Every sample classified Dirichlet
// needs exactly one.
struct DirichletSample {
  std::int64_t sample;
  std::int32_t valueRow;
};

// Sparse boundary-value table, #rows x columns, CSR: row r holds the entries
// [rowStart[r], rowStart[r+1]) of (column, value); absent entries are 0.
struct BoundaryValues {
  std::int32_t columns = 0;
  std::vector<std::int64_t> rowStart{0};  // #rows + 1
  std::vector<std::int32_t> column;       // #entries, each in [0, columns)
  std::vector<double> value;              // #entries

  std::int32_t rows() const { return static_cast<std::int32_t>(rowStart.size()) - 1; }
  // Appends a row; returns its index. columnsOf/valuesOf: count entries each.
  std::int32_t addRow(const std::int32_t* columnsOf, const double* valuesOf, int count);
  // A dense table: data is rows x columns, row-major.
  static BoundaryValues dense(std::int32_t rows, std::int32_t columns, const double* data);
};

struct LaplaceSystemInput {
  std::int32_t nx = 0, ny = 0, nz = 0;
  SampleIndex index() const { return {nx, ny, nz}; }
  std::vector<SampleClass> classes;       // nx*ny*nz, indexed by flat sample index
  std::vector<Cut> cuts;                  // #cuts, any order
  std::vector<DirichletSample> dirichlet; // one per Dirichlet sample, any order
  double tinyTheta = 1e-3;
};

struct LaplaceSystem {
  std::int32_t nx = 0, ny = 0, nz = 0;
  SampleIndex index() const { return {nx, ny, nz}; }
  std::int32_t unknownCount = 0;  // #U

  // Unknowns are numbered in increasing sample order (deterministic).
  std::vector<std::int64_t> sampleOfUnknown;  // #U
  std::vector<std::int32_t> unknownOfSample;  // nx*ny*nz, -1 where the sample is not Unknown
  // Effective classes after the tiny-theta rule (promoted samples are Dirichlet here).
  std::vector<SampleClass> classes;           // nx*ny*nz
  // All Dirichlet samples with their value rows, input ones and promoted ones, sorted by sample.
  std::vector<DirichletSample> dirichlet;
  std::vector<std::int64_t> promotedSamples;  // samples made Dirichlet by the tiny-theta rule, sorted

  // Matrix: A_ii = diagonal[i]; A_ij = -1 for j = neighbours[6 i + d] >= 0; -1 entries mark a
  // cut, Dirichlet or Outside neighbour (no coupling). Symmetric: neighbours[6i+d] = j implies
  // neighbours[6j + (d^1)] = i.
  std::vector<std::int32_t> neighbours;  // #U x 6
  std::vector<double> diagonal;          // #U

  // Right-hand side: b_i = sum over t in [termStart[i], termStart[i+1]) of
  // termWeight[t] * g(termRow[t]); weight 1/theta for a cut, 1 for a Dirichlet neighbour.
  std::vector<std::int64_t> termStart;   // #U + 1
  std::vector<std::int32_t> termRow;     // #terms
  std::vector<double> termWeight;        // #terms

  std::int64_t cutCount = 0;      // cuts used (one per cut segment)
  std::int64_t ignoredCuts = 0;   // cuts on non-Unknown samples, or superseded duplicates

  // b for the columns [firstColumn, firstColumn + lanes) of `values`: b is #U x lanes,
  // row-major ([unknown][lane]). Throws std::invalid_argument if a term names a row outside
  // the table. TBB-parallel, deterministic.
  void assembleRhs(const BoundaryValues& values, std::int32_t firstColumn, int lanes, double* b) const;
  // y = A x, x and y #U x lanes row-major.
  void multiply(const double* x, double* y, int lanes) const;
  // Sample coordinates of unknown i.
  void coordinates(std::int32_t i, std::int32_t& x, std::int32_t& y, std::int32_t& z) const;
};

// Builds the system. Throws std::invalid_argument (naming the sample) for: a class array of the
// wrong size, a cut with a bad sample index, direction or theta (not finite or outside [0, 1]),
// a negative value row, a Dirichlet sample without exactly one value, a value for a non-Dirichlet
// sample, an Unknown sample next to an Outside sample (or the grid's edge) without a cut, and a
// segment between two Unknown samples that is cut on one side only.
LaplaceSystem buildLaplaceSystem(const LaplaceSystemInput& input);

}  // namespace cagebake::harmonic
