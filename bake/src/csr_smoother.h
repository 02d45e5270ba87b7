// The composite V-cycle's smoothers over CSR levels (composite_mgpcg.h CompositeSmoother):
// what a level does before the coarse correction (pre, from x = 0) and after it (post).
// Symmetry of the V-cycle needs post to be the adjoint of pre:
//  - damped Jacobi: every sweep is x += omega_k D^-1 (b - A x), the same symmetric map;
//  - Chebyshev: x += p(D^-1 A) D^-1 (b - A x) with a fixed polynomial p (p(D^-1 A) D^-1 is
//    symmetric), pre and post the same;
//  - multicolour Gauss-Seidel: the colours in order before, in reverse order after (symmetric
//    SOR; a colour's rows are never coupled, so each colour is one parallel, order-free step).
#pragma once

#include "csr_level.h"
#include "parallel_buffer.h"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace cagebake::harmonic::composite {

// The smoother's per-call constants (from the options and the level).
struct SmootherParameters {
  int sweeps = 2;             // Jacobi / Gauss-Seidel sweeps, Chebyshev degree
  double jacobiOmega = 0.8;
  double sorOmega = 1.0;
  double chebyshevRatio = 8.0;  // lower end of the Chebyshev interval = upper / ratio
};

// A level's work vectors: x the iterate, spare and res #rows x L each.
template <class Real>
struct SmootherVectors {
  Real* x = nullptr;
  Real* spare = nullptr;
  Real* res = nullptr;
};

// x[0, m) = 0 in parallel chunks, like every other pass over a level (each V-cycle clears the
// fine level's n x L floats once; not measured separately: below this machine's noise).
template <class Real>
void zeroFill(Real* x, std::size_t m) {
  detail::parallelFill(x, m, Real(0), std::size_t(1) << 15);
}

// out = x + w D^-1 (b - A x) (x == nullptr: x = 0, out = w D^-1 b).
template <int L, class Real>
void jacobiStep(const CsrLevel<Real>& lv, const Real* b, const Real* x, Real w, Real* out) {
  forCells(lv.n, [&](std::int32_t i0, std::int32_t i1) {
    Lanes<L, Real> ax, xi, bi;
    for (std::int32_t i = i0; i < i1; ++i) {
      const std::size_t o = std::size_t(i) * L;
      ax = Lanes<L, Real>{};
      xi = Lanes<L, Real>{};
      if (x) {
        csrRow<L>(lv.A, x, i, ax);
        detail::loadLanes(xi, x + o);
      }
      detail::loadLanes(bi, b + o);
      xi += (w * lv.invDiag[i]) * (bi - ax);
      detail::storeLanes(out + o, xi);
    }
  });
}

// Gauss-Seidel on colour c, in place.
template <int L, class Real>
void colourStep(const CsrLevel<Real>& lv, const Real* b, int c, Real w, Real* x) {
  const std::int32_t* rows = lv.colourRows.data() + lv.colourStart[c];
  forShortRows(lv.colourStart[c + 1] - lv.colourStart[c], [&](std::int32_t k0, std::int32_t k1) {
    Lanes<L, Real> ax, xi, bi;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::int32_t i = rows[k];
      const std::size_t o = std::size_t(i) * L;
      csrRow<L>(lv.A, x, i, ax);
      detail::loadLanes(xi, x + o);
      detail::loadLanes(bi, b + o);
      xi += (w * lv.invDiag[i]) * (bi - ax);
      detail::storeLanes(x + o, xi);
    }
  });
}

// x = w D^-1 b on colour 0's rows (its Gauss-Seidel step from x = 0, without the product).
template <int L, class Real>
void firstColourFromZero(const CsrLevel<Real>& lv, const Real* b, Real w, Real* x) {
  const std::int32_t* rows = lv.colourRows.data();
  forShortRows(lv.colourStart[1], [&](std::int32_t k0, std::int32_t k1) {
    Lanes<L, Real> xi, bi;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::size_t o = std::size_t(rows[k]) * L;
      detail::loadLanes(bi, b + o);
      xi = Lanes<L, Real>{};
      xi += (w * lv.invDiag[rows[k]]) * (bi - Lanes<L, Real>{});
      detail::storeLanes(x + o, xi);
    }
  });
}

// Chebyshev step k >= 1: d = c1 d + c2 D^-1 (b - A x), then x += d (two passes: d reads x).
template <int L, class Real>
void chebyshevStep(const CsrLevel<Real>& lv, const Real* b, Real c1, Real c2, Real* d, Real* x) {
  forCells(lv.n, [&](std::int32_t i0, std::int32_t i1) {
    Lanes<L, Real> ax, bi, di;
    for (std::int32_t i = i0; i < i1; ++i) {
      const std::size_t o = std::size_t(i) * L;
      csrRow<L>(lv.A, x, i, ax);
      detail::loadLanes(bi, b + o);
      detail::loadLanes(di, d + o);
      di = c1 * di + (c2 * lv.invDiag[i]) * (bi - ax);
      detail::storeLanes(d + o, di);
    }
  });
  forCells(lv.n, [&](std::int32_t i0, std::int32_t i1) {
    Lanes<L, Real> xi, di;
    for (std::int32_t i = i0; i < i1; ++i) {
      const std::size_t o = std::size_t(i) * L;
      detail::loadLanes(xi, x + o);
      detail::loadLanes(di, d + o);
      xi += di;
      detail::storeLanes(x + o, xi);
    }
  });
}

// x = x + p(D^-1 A) D^-1 (b - A x), p the Chebyshev polynomial of degree `sweeps` for the
// interval [lambdaMax / ratio, lambdaMax] (Adams, Brezina, Hu & Tuminaro 2003, algorithm 1);
// fromZero: x = 0 on entry (not read). Same coefficients on every call: a fixed polynomial.
template <int L, class Real>
void chebyshev(const CsrLevel<Real>& lv, const Real* b, const SmootherParameters& sp, bool fromZero, SmootherVectors<Real>& v) {
  const double hi = lv.lambdaMax, lo = hi / sp.chebyshevRatio;
  const double theta = 0.5 * (hi + lo), delta = 0.5 * (hi - lo), sigma = theta / delta;
  double rho = 1.0 / sigma;
  const std::size_t m = std::size_t(lv.n) * L;
  Real* d = v.spare;
  // d = D^-1 (b - A x) / theta, x += d
  if (fromZero) {
    jacobiStep<L>(lv, b, static_cast<const Real*>(nullptr), Real(1.0 / theta), d);
    std::copy(d, d + m, v.x);
  } else {
    zeroFill(d, m);
    chebyshevStep<L>(lv, b, Real(0), Real(1.0 / theta), d, v.x);
  }
  for (int k = 1; k < sp.sweeps; ++k) {
    const double rhoNew = 1.0 / (2.0 * sigma - rho);
    chebyshevStep<L>(lv, b, Real(rhoNew * rho), Real(2.0 * rhoNew / delta), d, v.x);
    rho = rhoNew;
  }
}

enum class SmootherKind { Jacobi, Chebyshev, MulticolourGaussSeidel };

// Jacobi's damping on this level: jacobiOmega x 2 / (Gershgorin's bound on lambda_max(D^-1 A)),
// so that omega lambda_max < 2 on every level (the smoother's A-norm convergence, which the
// V-cycle's definiteness needs): the 7-point level 0 has bound 2 (the weight is jacobiOmega),
// the 27-point Galerkin levels 3.56 (lambda_max(D^-1 A) is that, 24 / 6.75, in the interior).
template <class Real>
Real jacobiWeight(const CsrLevel<Real>& lv, const SmootherParameters& sp) {
  return Real(sp.jacobiOmega * 2.0 / lv.lambdaMax);
}

// Pre-smoothing from x = 0; v.x may be swapped with v.spare (Jacobi).
template <int L, class Real>
void preSmooth(SmootherKind kind, const CsrLevel<Real>& lv, const Real* b, const SmootherParameters& sp, SmootherVectors<Real>& v) {
  const std::size_t m = std::size_t(lv.n) * L;
  if (sp.sweeps <= 0) {
    zeroFill(v.x, m);
    return;
  }
  switch (kind) {
    case SmootherKind::Jacobi:
      jacobiStep<L>(lv, b, static_cast<const Real*>(nullptr), jacobiWeight<Real>(lv, sp), v.x);
      for (int s = 1; s < sp.sweeps; ++s) {
        jacobiStep<L>(lv, b, static_cast<const Real*>(v.x), jacobiWeight<Real>(lv, sp), v.spare);
        std::swap(v.x, v.spare);
      }
      break;
    case SmootherKind::Chebyshev: chebyshev<L>(lv, b, sp, true, v); break;
    case SmootherKind::MulticolourGaussSeidel: {
      // From x = 0 the first colour sees only zeros: x = w D^-1 b there (what its step computes).
      zeroFill(v.x, m);
      firstColourFromZero<L>(lv, b, Real(sp.sorOmega), v.x);
      const int colours = int(lv.colourStart.size()) - 1;
      for (int s = 0; s < sp.sweeps; ++s)
        for (int c = s == 0 ? 1 : 0; c < colours; ++c) colourStep<L>(lv, b, c, Real(sp.sorOmega), v.x);
      break;
    }
  }
}

// Post-smoothing: the adjoint of preSmooth.
template <int L, class Real>
void postSmooth(SmootherKind kind, const CsrLevel<Real>& lv, const Real* b, const SmootherParameters& sp, SmootherVectors<Real>& v) {
  switch (kind) {
    case SmootherKind::Jacobi:
      for (int s = 0; s < sp.sweeps; ++s) {
        jacobiStep<L>(lv, b, static_cast<const Real*>(v.x), jacobiWeight<Real>(lv, sp), v.spare);
        std::swap(v.x, v.spare);
      }
      break;
    case SmootherKind::Chebyshev:
      if (sp.sweeps > 0) chebyshev<L>(lv, b, sp, false, v);
      break;
    case SmootherKind::MulticolourGaussSeidel: {
      const int colours = int(lv.colourStart.size()) - 1;
      for (int s = 0; s < sp.sweeps; ++s)
        for (int c = colours - 1; c >= 0; --c) colourStep<L>(lv, b, c, Real(sp.sorOmega), v.x);
      break;
    }
  }
}

}  // namespace cagebake::harmonic::composite
