// The exact solve on the composite multigrid's coarsest level (composite_mgpcg.h): Eigen's
// dense Cholesky (LLT) when the level has at most denseBelow unknowns, else Eigen's sparse
// SimplicialLDLT (AMD ordering). Both factor in double, once; each lane is solved on its own
// (a vector right-hand side), so a lane's result does not depend on the other lanes.
// Eigen stays inside composite_coarsest.cpp (no Eigen types in this header).
#pragma once

#include "csr_matrix.h"

#include <cstddef>
#include <cstdint>
#include <memory>

namespace cagebake::harmonic::composite {

class CoarsestSolve {
 public:
  // Factors the SPD matrix A (read once, not kept). A numerically singular A (a pivot below
  // 1e-10 of its diagonal: P^T A P of a prolongation with dependent columns is only
  // semidefinite) is factored as A + 1e-8 diag(A) instead (shifted() is then true). Throws
  // std::runtime_error when even that fails (A not positive semidefinite).
  CoarsestSolve(const CsrMatrix& A, std::int32_t denseBelow);
  ~CoarsestSolve();
  CoarsestSolve(const CoarsestSolve&) = delete;
  CoarsestSolve& operator=(const CoarsestSolve&) = delete;

  // x = A^-1 b for `lanes` lanes (#rows x lanes, row-major); work: 2 #rows doubles.
  void solve(const float* b, std::size_t lanes, double* work, float* x) const;
  void solve(const double* b, std::size_t lanes, double* work, double* x) const;

  std::int32_t size() const { return n_; }
  bool dense() const { return dense_; }
  bool shifted() const { return shifted_; }
  // Bytes of the factor.
  std::size_t bytes() const { return bytes_; }
  // Bytes of the factor of an n-row matrix with nnz entries, before factoring (sparse: the
  // fill of a 3D nested-dissection-like ordering, ~ nnz x n^(1/3), an estimate).
  static std::size_t estimateBytes(std::int64_t n, std::int64_t nnz, std::int32_t denseBelow);

 private:
  struct Impl;
  template <class Real>
  void solveLanes(const Real* b, std::size_t lanes, double* work, Real* x) const;
  std::unique_ptr<Impl> impl_;
  std::int32_t n_ = 0;
  bool dense_ = true;
  bool shifted_ = false;
  std::size_t bytes_ = 0;
};

}  // namespace cagebake::harmonic::composite
