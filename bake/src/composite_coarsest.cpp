// Eigen's direct solvers for the coarsest composite level (composite_coarsest.h).
#include "composite_coarsest.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace cagebake::harmonic::composite {

struct CoarsestSolve::Impl {
  Eigen::LLT<Eigen::MatrixXd> dense;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> sparse;
};

CoarsestSolve::~CoarsestSolve() = default;

namespace {

// A pivot this small relative to its row's diagonal means A is (numerically) singular: a
// prolongation with dependent columns makes P^T A P only semidefinite.
constexpr double kSingularPivot = 1e-10;
// The relative shift then added to the diagonal (the preconditioner stays SPD; its coarse
// correction in the null space of P is multiplied by P, i.e. by ~0).
constexpr double kShift = 1e-8;

}  // namespace

CoarsestSolve::CoarsestSolve(const CsrMatrix& A, std::int32_t denseBelow)
    : impl_(std::make_unique<Impl>()), n_(A.rows), dense_(A.rows <= denseBelow) {
  const Eigen::Index n = A.rows;
  Eigen::VectorXd diag = Eigen::VectorXd::Zero(n);
  for (std::int32_t r = 0; r < A.rows; ++r)
    for (std::int64_t e = A.rowStart[r]; e < A.rowStart[r + 1]; ++e)
      if (A.column[e] == r) diag[r] = A.value[e];
  if (dense_) {
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
    for (std::int32_t r = 0; r < A.rows; ++r)
      for (std::int64_t e = A.rowStart[r]; e < A.rowStart[r + 1]; ++e) M(r, A.column[e]) = A.value[e];
    auto singular = [&] {
      if (impl_->dense.info() != Eigen::Success) return true;
      const Eigen::MatrixXd& L = impl_->dense.matrixLLT();
      for (Eigen::Index i = 0; i < n; ++i)
        if (!(L(i, i) * L(i, i) > kSingularPivot * diag[i])) return true;
      return false;
    };
    impl_->dense.compute(M);
    if (singular()) {
      shifted_ = true;
      M.diagonal() += kShift * diag;
      impl_->dense.compute(M);
      if (singular()) throw std::runtime_error("composite MGPCG: the coarsest matrix is not positive (semi)definite");
    }
    bytes_ = std::size_t(n) * std::size_t(n) * 8;
    return;
  }
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(A.value.size() + std::size_t(n));
  for (std::int32_t r = 0; r < A.rows; ++r)
    for (std::int64_t e = A.rowStart[r]; e < A.rowStart[r + 1]; ++e) t.emplace_back(r, A.column[e], A.value[e]);
  Eigen::SparseMatrix<double> M(n, n);
  M.setFromTriplets(t.begin(), t.end());
  // D's pivots against the largest diagonal entry (the factor is in the permuted order).
  const double scale = n > 0 ? diag.maxCoeff() : 1.0;
  auto singular = [&] {
    return impl_->sparse.info() != Eigen::Success || (n > 0 && !(impl_->sparse.vectorD().minCoeff() > kSingularPivot * scale));
  };
  impl_->sparse.compute(M);
  if (singular()) {
    shifted_ = true;
    for (Eigen::Index i = 0; i < n; ++i) M.coeffRef(i, i) += kShift * diag[i];
    impl_->sparse.compute(M);
    if (singular()) throw std::runtime_error("composite MGPCG: the coarsest matrix is not positive (semi)definite");
  }
  bytes_ = std::size_t(impl_->sparse.matrixL().nestedExpression().nonZeros()) * 12 + std::size_t(n) * 40;
}

template <class Real>
void CoarsestSolve::solveLanes(const Real* b, std::size_t L, double* work, Real* x) const {
  const std::size_t n = std::size_t(n_);
  Eigen::Map<Eigen::VectorXd> rhs(work, Eigen::Index(n)), sol(work + n, Eigen::Index(n));
  for (std::size_t l = 0; l < L; ++l) {
    for (std::size_t i = 0; i < n; ++i) rhs[Eigen::Index(i)] = static_cast<double>(b[i * L + l]);
    if (dense_) sol = impl_->dense.solve(rhs);
    else sol = impl_->sparse.solve(rhs);
    for (std::size_t i = 0; i < n; ++i) x[i * L + l] = static_cast<Real>(sol[Eigen::Index(i)]);
  }
}

void CoarsestSolve::solve(const float* b, std::size_t L, double* work, float* x) const { solveLanes(b, L, work, x); }
void CoarsestSolve::solve(const double* b, std::size_t L, double* work, double* x) const { solveLanes(b, L, work, x); }

std::size_t CoarsestSolve::estimateBytes(std::int64_t n, std::int64_t nnz, std::int32_t denseBelow) {
  if (n <= denseBelow) return std::size_t(n) * std::size_t(n) * 8;
  const double fill = double(nnz) * std::cbrt(double(n));
  return std::size_t(fill * 12.0 + double(n) * 40.0 + double(nnz) * 16.0);
}

}  // namespace cagebake::harmonic::composite
