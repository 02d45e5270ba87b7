// Helpers for the adaptive-grid tests: implicit domains with exact cuts, Eigen solves, and the
// runtime's level-selection rule (coord/adaptive_design.md "Runtime rule"), written here
// independently of the product's samplers.
#pragma once

#include <Eigen/Sparse>

#include <array>
#include <functional>
#include <vector>

#include "adaptive_layout.h"
#include "cagebake/bake/laplace_system.h"
#include "composite_system.h"
#include "csr_matrix.h"

namespace cagebake::testing {

using Point = std::array<double, 3>;  // fine index coordinates

// A domain {phi < 0} on an n x n x n lattice (samples 1..n-2 only; the outer layer stays Outside),
// with the exact crossing of every inside-outside segment (bisection to round-off) and one
// boundary-value column per function, evaluated at the crossing.
struct ImplicitDomain {
  harmonic::LaplaceSystemInput input;
  harmonic::BoundaryValues values;
};
ImplicitDomain implicitDomain(int n, const std::function<double(const Point&)>& phi,
                              const std::vector<std::function<double(const Point&)>>& functions, double tinyTheta);

Eigen::SparseMatrix<double> toEigen(const harmonic::CsrMatrix& a);

// x = A^-1 b by sparse Cholesky (small systems) or CG to 1e-15 relative (larger ones).
Eigen::VectorXd solveCholesky(const harmonic::CsrMatrix& a, const Eigen::VectorXd& b);
Eigen::VectorXd solveCg(const harmonic::CsrMatrix& a, const Eigen::VectorXd& b);

// The stored values of every level by the design's runtime rule: at a point, the finest level
// whose cell holding the point has all 8 corners stored at that level, sampled trilinearly.
class RuntimeSampler {
 public:
  RuntimeSampler(const std::vector<harmonic::StoredNode>& stored, const std::vector<double>& nodeValues, int levels);
  // false when no level holds the point.
  bool sample(const Point& p, double& value, int& level) const;

 private:
  std::vector<harmonic::SparseCells> sets_;
  std::vector<std::vector<double>> values_;
};

}  // namespace cagebake::testing
