// Dense Cholesky of the coarsest multigrid level (coarsest_solve.h).
#include "coarsest_solve.h"

#include <cmath>
#include <stdexcept>

namespace cagebake::harmonic::multigrid {

CoarsestCholesky::CoarsestCholesky(const MultigridLevel& cl) : n_(std::size_t(cl.n)) {
  const std::size_t nc = n_;
  factor_.assign(nc * nc, 0.0);
  std::vector<double>& Lm = factor_;
  for (std::size_t i = 0; i < nc; ++i) {
    Lm[i * nc + i] = cl.diag[i];
    for (int d = 0; d < 6; ++d) {
      const std::int32_t j = cl.nbr[6 * i + d];
      if (j >= 0) Lm[i * nc + std::size_t(j)] = -cl.off;
    }
  }
  for (std::size_t j = 0; j < nc; ++j) {
    double s = Lm[j * nc + j];
    for (std::size_t k = 0; k < j; ++k) s -= Lm[j * nc + k] * Lm[j * nc + k];
    if (!(s > 0.0)) throw std::logic_error("Mgpcg: coarsest matrix is not positive definite");
    const double ljj = std::sqrt(s);
    Lm[j * nc + j] = ljj;
    for (std::size_t i = j + 1; i < nc; ++i) {
      double t = Lm[i * nc + j];
      for (std::size_t k = 0; k < j; ++k) t -= Lm[i * nc + k] * Lm[j * nc + k];
      Lm[i * nc + j] = t / ljj;
    }
    for (std::size_t i = 0; i < j; ++i) Lm[i * nc + j] = 0.0;  // keep only the lower triangle
  }
}

void CoarsestCholesky::solve(const VReal* b, std::size_t L, double* x, VReal* out) const {
  const std::size_t nc = n_;
  const double* Lm = factor_.data();
  for (std::size_t i = 0; i < nc; ++i) {  // L y = b
    double* xi = x + i * L;
    for (std::size_t l = 0; l < L; ++l) xi[l] = static_cast<double>(b[i * L + l]);
    for (std::size_t j = 0; j < i; ++j) {
      const double a = Lm[i * nc + j];
      if (a == 0.0) continue;
      const double* xj = x + j * L;
      for (std::size_t l = 0; l < L; ++l) xi[l] -= a * xj[l];
    }
    const double inv = 1.0 / Lm[i * nc + i];
    for (std::size_t l = 0; l < L; ++l) xi[l] *= inv;
  }
  for (std::size_t ii = nc; ii-- > 0;) {  // L^T x = y
    double* xi = x + ii * L;
    for (std::size_t j = ii + 1; j < nc; ++j) {
      const double a = Lm[j * nc + ii];
      if (a == 0.0) continue;
      const double* xj = x + j * L;
      for (std::size_t l = 0; l < L; ++l) xi[l] -= a * xj[l];
    }
    const double inv = 1.0 / Lm[ii * nc + ii];
    for (std::size_t l = 0; l < L; ++l) xi[l] *= inv;
  }
  for (std::size_t e = 0; e < nc * L; ++e) out[e] = static_cast<VReal>(x[e]);
}

}  // namespace cagebake::harmonic::multigrid
