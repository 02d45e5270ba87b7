// Baseline for cagebake_bench_harmonic: OpenVDB's own Poisson machinery (tools/PoissonSolver.h,
// math/ConjGradient.h: CG preconditioned by incomplete Cholesky), one solve per cage vertex, on
// the same grid and the same Gibou boundary rows as our Laplace system (docs/harmonic.md).
//
// Domain: the Unknown samples of `system`, as active voxels at Coord(i, j, k) (the bake's index
// space). Matrix: createISLaplacianWithBoundaryConditions with the compact 7-point stencil
// (staggered = true), built once; OpenVDB's convention is diagonal -6 and +1 per neighbour, so for
// each neighbour outside the active domain the boundary functor adds our boundary term with the
// opposite sign: a cut at fraction theta with value g gives diagonal -= 1/theta, source -= g/theta;
// a Dirichlet neighbour (tiny-theta rule) with value g gives diagonal -= 1, source -= g. The
// matrix is then negated (SPD) as tools::poisson::solve does, and math::pcg::solve runs per vertex
// with the right-hand side assembled from the same terms.
//
// What OpenVDB cannot express: its Laplacian couples every pair of active face neighbours, so two
// Unknown samples separated by a cut (a wall thinner than a voxel) stay coupled and that cut term
// is dropped; such segments are counted (thinWallSegments) and printed.
//
// This header is OpenVDB-free so that only openvdb_poisson_baseline.cpp pays for OpenVDB's headers.
#pragma once

#include <cstdint>
#include <vector>

#include "cagebake/bake/laplace_system.h"

namespace cagebake::bench {

struct VdbPoissonOptions {
  // OpenVDB's stopping test: ||r||_inf <= relativeTolerance * ||b||_inf (plain max norm).
  double relativeTolerance = 1e-8;
  int maxIterations = 20000;
  // false: matrix and incomplete Cholesky built once, math::pcg::solve per vertex (the most
  // favourable use). true: tools::poisson::solveWithBoundaryConditions per vertex, the
  // library's one-call API, which rebuilds the index tree, interior mask, matrix and
  // factorisation on every call and returns a tree (its setup then counts as solve time).
  bool perVertexApi = false;
};

struct VdbPoissonResult {
  std::int64_t unknowns = 0;
  std::int64_t thinWallSegments = 0;  // cut segments between two Unknown samples (OpenVDB couples them)
  std::int64_t anomalies = 0;         // boundary functor calls with no matching term (must be 0)
  bool incompleteCholesky = true;     // false: IC failed its check and Jacobi was used
  double setupSeconds = 0.0;          // domain + index tree, Laplacian with boundary rows, IC factorisation
  double solveSeconds = 0.0;          // sum over vertices of right-hand side + pcg::solve
  double sourceCheck = 0.0;           // max |source from the boundary functor - own rhs|, first vertex
  std::vector<int> iterations;        // per solved vertex
  std::vector<double> relativeError;  // ||r||_inf / ||b||_inf reached, per solved vertex
  std::vector<char> success;          // pcg::State::success, per solved vertex
};

// Solves vertex columns `vertices` of `values` one at a time. The solutions of the vertices in
// `keep` (each also in `vertices`) are returned in `kept`: #U x keep.size(), row-major, our
// unknown order.
VdbPoissonResult solveWithOpenVdbPoisson(const harmonic::LaplaceSystem& system, const harmonic::BoundaryValues& values,
                                         const std::vector<int>& vertices, const std::vector<int>& keep,
                                         const VdbPoissonOptions& options, std::vector<double>& kept);

}  // namespace cagebake::bench
