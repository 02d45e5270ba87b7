// The exact solve on the coarsest multigrid level: a dense Cholesky factorisation L L^T = A_c
// of its (small: <= MgpcgOptions::maxCoarsestUnknowns cells) operator, and lane-wise forward
// and back substitution in double.
#pragma once

#include "multigrid_level.h"

#include <cstddef>
#include <vector>

namespace cagebake::harmonic::multigrid {

class CoarsestCholesky {
 public:
  // Factors the level's matrix (read once; the level is not kept).
  // Throws std::logic_error when it is not positive definite (a bug: A_c is an M-matrix).
  explicit CoarsestCholesky(const MultigridLevel& level);

  // x = A_c^-1 b for `lanes` lanes (#cells x lanes, row-major): b is widened to double into
  // `work` (#cells x lanes), solved there, and rounded into x.
  void solve(const VReal* b, std::size_t lanes, double* work, VReal* x) const;

  std::size_t bytes() const { return factor_.size() * 8; }

 private:
  std::size_t n_ = 0;
  std::vector<double> factor_;  // n x n lower factor, row-major
};

}  // namespace cagebake::harmonic::multigrid
