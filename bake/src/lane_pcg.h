// Preconditioned conjugate gradients for L right-hand sides ("lanes") at once, over an operator
// and a preconditioner interface (mgpcg.h "Stopping", "Parallelism and determinism"). Each
// lane has its own CG scalars, stopping test and report; one pass over the rows serves all.
//
// Operator (multigrid_level.h LevelOperator): a symmetric positive definite A on n rows, in
// double:
//   std::int32_t size() const;  double diagonal(i) const;
//   template <int L> void applyRow(const double* x, i, Lanes<L, double>& ax) const;  // (A x)_i
//   template <int L> void residual(const double* x, const double* b, double* out) const;
// Preconditioner (multigrid_vcycle.h Vcycle): a symmetric positive definite M^-1 in its own
// precision Real:
//   using Real = ...;  Real* input() const;  const Real* apply() const;  // M^-1 input()
// CG writes r rounded to Real into input() (n x L) and reads z = apply().
//
// Determinism: reductions run over fixed chunks of kPcgReductionChunk rows whose partials are
// combined in chunk order, so results are bitwise identical for any number of threads.
#pragma once

#include "multigrid_level.h"
#include "parallel_buffer.h"

#include "cagebake/bake/mgpcg.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace cagebake::harmonic::multigrid {

constexpr std::int32_t kPcgReductionChunk = 2048;

struct PcgSettings {
  double tolerance = 1e-6;      // the stopping test's (already scaled by SolveControl)
  bool diagonalScaled = true;   // StoppingNorm::DiagonalScaled (else Plain)
  int maxIterations = 200;
};

// Lane widths with compiled kernels (Widths ascending): the smallest of them >= lanes (the
// largest above them all), and f(std::integral_constant<int, W>) for the one equal to lanes
// (std::logic_error naming `solver` for another).
template <int... Widths>
constexpr int compiledWidthOf(int lanes) {
  constexpr int widths[] = {Widths...};
  for (int w : widths)
    if (lanes <= w) return w;
  return widths[sizeof...(Widths) - 1];
}
template <int... Widths, class F>
void dispatchWidth(const char* solver, int lanes, F&& f) {
  const bool found = ((lanes == Widths ? (f(std::integral_constant<int, Widths>{}), true) : false) || ...);
  if (!found) throw std::logic_error(std::string(solver) + ": no kernel for " + std::to_string(lanes) + " lanes");
}

// The stopping test of a solver's options (tolerance, norm, maxIterations: MgpcgOptions and
// CompositeMgpcgOptions) for one solve's control.
template <class Options>
PcgSettings pcgSettings(const Options& options, const SolveControl& control) {
  PcgSettings s;
  s.tolerance = options.tolerance * control.toleranceScale;
  s.diagonalScaled = options.norm == StoppingNorm::DiagonalScaled;
  s.maxIterations = options.maxIterations;
  return s;
}

// Rows of `from` lanes copied into rows of `to` lanes (the first min of the two; zeros after).
inline void copyLaneRows(const double* src, std::size_t from, double* dst, std::size_t to, std::size_t n) {
  const std::size_t m = std::min(from, to);
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(src + i * from, src + i * from + m, dst + i * to);
    std::fill(dst + i * to + m, dst + (i + 1) * to, 0.0);
  }
}

// Solves `lanes` right-hand sides b, x (n x lanes) with solveCompiled(b, x) -> SolveReport,
// which runs at the compiled `width` >= lanes. Another width runs zero-padded to it: the
// padding lanes have b = 0, so they take no iterations and leave the others' arithmetic alone;
// the report keeps the first `lanes` lanes.
template <class SolveCompiled>
SolveReport solvePadded(std::size_t n, int width, int lanes, const double* b, double* x, const SolveControl& control,
                        SolveCompiled&& solveCompiled) {
  if (lanes == width) return solveCompiled(b, x);
  const std::size_t L = std::size_t(lanes), P = std::size_t(width);
  std::vector<double> bp(n * P), xp(n * P, 0.0);
  copyLaneRows(b, L, bp.data(), P, n);
  if (control.initialGuess) copyLaneRows(x, L, xp.data(), P, n);
  SolveReport report = solveCompiled(bp.data(), xp.data());
  copyLaneRows(xp.data(), P, x, L, n);
  report.lanes.resize(L);
  return report;
}

// CG's vectors (n x lanes, double) and per-lane scalars.
struct PcgBuffers {
  detail::Buffer<double> r, p, q;
  std::vector<double> partial;  // #chunks x lanes
  std::vector<double> rho, rhoNew, alpha, beta, bnorm, rnorm, sums;
  std::vector<char> active;

  PcgBuffers(std::int32_t n, std::size_t L) {
    detail::parallelAssign(r, std::size_t(n) * L, 0.0);
    detail::parallelAssign(p, std::size_t(n) * L, 0.0);
    detail::parallelAssign(q, std::size_t(n) * L, 0.0);
    partial.assign(chunks(n) * L, 0.0);
    for (auto* v : {&rho, &rhoNew, &alpha, &beta, &bnorm, &rnorm, &sums}) v->assign(L, 0.0);
    active.assign(L, 0);
  }
  static std::size_t chunks(std::int32_t n) { return (std::size_t(n) + kPcgReductionChunk - 1) / kPcgReductionChunk; }
  // Bytes of r, p, q and the partial sums.
  static std::size_t bytes(std::int32_t n, std::size_t L) { return 3 * std::size_t(n) * L * 8 + chunks(n) * L * 8; }
};

// out = r rounded to Real, element by element (n x L).
template <class Real>
void roundLanes(const double* r, std::int32_t n, std::size_t L, Real* out) {
  forCells(n, [&](std::int32_t i0, std::int32_t i1) {
    for (std::size_t e = std::size_t(i0) * L; e < std::size_t(i1) * L; ++e) out[e] = static_cast<Real>(r[e]);
  });
}

// Lane-wise helpers for both vector and one-lane (scalar) Lanes, computed as the scalar code
// did: m = std::max(m, sc |v|) (the new value only where m < it), and the conversions between
// precisions. (Out-parameters: see lane_vector.h.)
template <class V>
inline void maxScaledAbsInto(V& m, double sc, const V& v) {
  if constexpr (std::is_arithmetic_v<V>) {
    m = std::max(m, sc * std::abs(v));
  } else {
    const V t = sc * (v < 0 ? -v : v);
    m = m < t ? t : m;
  }
}
template <class From, class To>
inline void convertLanes(const From& f, To& t) {
  if constexpr (std::is_arithmetic_v<From>) t = static_cast<To>(f);
  else t = __builtin_convertvector(f, To);
}

template <int L, class Operator, class Preconditioner>
class LanePcg {
 public:
  using Real = typename Preconditioner::Real;

  LanePcg(const Operator& A, const Preconditioner& M, PcgBuffers& buffers, const PcgSettings& settings)
      : A_(A), M_(M), buf_(buffers), s_(settings), n_(A.size()), chunks_(std::int32_t(PcgBuffers::chunks(n_))) {}

  // Solves A x = b (n x L each, row-major); x on entry is the initial guess when initialGuess,
  // else overwritten from 0.
  SolveReport solve(const double* b, double* x, bool initialGuess) {
    report_ = SolveReport{};
    report_.lanes.assign(std::size_t(L), LaneReport{});
    if (n_ == 0) {
      for (auto& l : report_.lanes) l.converged = true;
      return report_;
    }
    start(b, x, initialGuess);
    for (int it = 1; it <= s_.maxIterations && activeCount_ > 0; ++it) {
      report_.iterations = it;
      const Real* z = M_.apply();
      updateDirection(z, it);
      stepLength();
      step(x);
      stopConverged(it);
    }
    finishReport(b, x);
    return report_;
  }

 private:
  using D = Lanes<L, double>;
  using F = Lanes<L, Real>;

  // body(c) for every reduction chunk c.
  template <class Body>
  void chunkLoop(Body&& body) const {
    if (chunks_ == 1) {
      body(0);
      return;
    }
    tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, chunks_, 1), [&](const tbb::blocked_range<std::int32_t>& rg) {
      for (std::int32_t c = rg.begin(); c < rg.end(); ++c) body(c);
    });
  }
  // Per-lane sum (or max) of the chunk partials, in chunk order.
  void combine(double* out, bool isMax) const {
    const double* partial = buf_.partial.data();
    for (int l = 0; l < L; ++l) out[l] = 0.0;
    for (std::int32_t c = 0; c < chunks_; ++c)
      for (int l = 0; l < L; ++l) {
        const double v = partial[std::size_t(c) * L + l];
        out[l] = isMax ? std::max(out[l], v) : out[l] + v;
      }
  }
  void chunkRange(std::int32_t c, std::int32_t& i0, std::int32_t& i1) const {
    i0 = c * kPcgReductionChunk;
    i1 = std::min(n_, i0 + kPcgReductionChunk);
  }
  // max |S v| per lane (S = D^-1 or I).
  void infNorm(const double* v, double* out, bool useScale) const {
    double* partial = buf_.partial.data();
    chunkLoop([&](std::int32_t c) {
      std::int32_t i0, i1;
      chunkRange(c, i0, i1);
      D m = {}, vi;
      for (std::int32_t i = i0; i < i1; ++i) {
        const double sc = useScale ? 1.0 / A_.diagonal(i) : 1.0;
        detail::loadLanes(vi, v + std::size_t(i) * L);
        maxScaledAbsInto(m, sc, vi);
      }
      detail::storeLanes(partial + std::size_t(c) * L, m);
    });
    combine(out, true);
  }
  void deactivate(int l) {
    buf_.active[l] = 0;
    --activeCount_;
  }

  // x = 0, r = b (or r = b - A x from the guess); input() holds r in the preconditioner's
  // precision (kept up to date by step(), so the preconditioner needs no pass of its own).
  void start(const double* b, double* x, bool initialGuess) {
    double* r = buf_.r.data();
    if (initialGuess) {
      A_.template residual<L>(static_cast<const double*>(x), b, r);
    } else {
      std::fill(x, x + std::size_t(n_) * L, 0.0);
      std::copy(b, b + std::size_t(n_) * L, r);
    }
    rounded_ = M_.input();
    roundLanes(static_cast<const double*>(r), n_, std::size_t(L), rounded_);
    infNorm(b, buf_.bnorm.data(), s_.diagonalScaled);
    activeCount_ = 0;
    for (int l = 0; l < L; ++l) {
      buf_.active[l] = buf_.bnorm[l] > 0.0;
      activeCount_ += buf_.active[l];
      buf_.rho[l] = 0.0;
      if (!buf_.active[l]) report_.lanes[l].converged = true;
    }
    if (initialGuess) {  // lanes the guess already solves take no iteration
      infNorm(r, buf_.rnorm.data(), s_.diagonalScaled);
      for (int l = 0; l < L; ++l)
        if (buf_.active[l] && buf_.rnorm[l] <= s_.tolerance * buf_.bnorm[l]) deactivate(l);
    }
  }

  // rho = r.z, beta = rho / rho_old (a lane with rho <= 0 breaks down), p = z + beta p.
  void updateDirection(const Real* z, int it) {
    const double* r = buf_.r.data();
    double* p = buf_.p.data();
    double* partial = buf_.partial.data();
    chunkLoop([&](std::int32_t c) {
      std::int32_t i0, i1;
      chunkRange(c, i0, i1);
      D s = {}, ri, zi;
      F zf;
      for (std::int32_t i = i0; i < i1; ++i) {
        detail::loadLanes(ri, r + std::size_t(i) * L);
        detail::loadLanes(zf, z + std::size_t(i) * L);
        convertLanes(zf, zi);
        s += ri * zi;
      }
      detail::storeLanes(partial + std::size_t(c) * L, s);
    });
    combine(buf_.rhoNew.data(), false);
    for (int l = 0; l < L; ++l) {
      buf_.beta[l] = (it > 1 && buf_.active[l]) ? buf_.rhoNew[l] / buf_.rho[l] : 0.0;
      if (buf_.active[l] && !(buf_.rhoNew[l] > 0.0)) {
        deactivate(l);
        report_.lanes[l].breakdown = true;
      }
    }
    D beta;
    detail::loadLanes(beta, buf_.beta.data());
    forCells(n_, [&](std::int32_t i0, std::int32_t i1) {
      D pi, zi;
      F zf;
      for (std::int32_t i = i0; i < i1; ++i) {
        const std::size_t o = std::size_t(i) * L;
        detail::loadLanes(zf, z + o);
        detail::loadLanes(pi, p + o);
        convertLanes(zf, zi);
        detail::storeLanes(p + o, D(zi + beta * pi));
      }
    });
  }

  // q = A p, alpha = rho / p.q (a lane with p.q <= 0 breaks down).
  void stepLength() {
    const double* p = buf_.p.data();
    double* q = buf_.q.data();
    double* partial = buf_.partial.data();
    chunkLoop([&](std::int32_t c) {
      std::int32_t i0, i1;
      chunkRange(c, i0, i1);
      D s = {}, ap, pi;
      for (std::int32_t i = i0; i < i1; ++i) {
        A_.template applyRow<L>(p, i, ap);
        const std::size_t o = std::size_t(i) * L;
        detail::storeLanes(q + o, ap);
        detail::loadLanes(pi, p + o);
        s += pi * ap;
      }
      detail::storeLanes(partial + std::size_t(c) * L, s);
    });
    combine(buf_.sums.data(), false);
    for (int l = 0; l < L; ++l) {
      buf_.alpha[l] = 0.0;
      if (!buf_.active[l]) continue;
      if (!(buf_.sums[l] > 0.0)) {
        deactivate(l);
        report_.lanes[l].breakdown = true;
        continue;
      }
      buf_.alpha[l] = buf_.rhoNew[l] / buf_.sums[l];
      buf_.rho[l] = buf_.rhoNew[l];
    }
  }

  // x += alpha p, r -= alpha q, max |S r| per lane, r rounded for the next preconditioning.
  void step(double* x) {
    const double* p = buf_.p.data();
    const double* q = buf_.q.data();
    double* r = buf_.r.data();
    double* partial = buf_.partial.data();
    Real* rounded = rounded_;
    const bool scaled = s_.diagonalScaled;
    D alpha;
    detail::loadLanes(alpha, buf_.alpha.data());
    chunkLoop([&](std::int32_t c) {
      std::int32_t i0, i1;
      chunkRange(c, i0, i1);
      D m = {}, xi, pi, ri, qi;
      F rf;
      for (std::int32_t i = i0; i < i1; ++i) {
        const std::size_t o = std::size_t(i) * L;
        const double sc = scaled ? 1.0 / A_.diagonal(i) : 1.0;
        detail::loadLanes(xi, x + o);
        detail::loadLanes(pi, p + o);
        detail::loadLanes(ri, r + o);
        detail::loadLanes(qi, q + o);
        xi += alpha * pi;
        ri -= alpha * qi;
        detail::storeLanes(x + o, xi);
        detail::storeLanes(r + o, ri);
        convertLanes(ri, rf);
        detail::storeLanes(rounded + o, rf);
        maxScaledAbsInto(m, sc, ri);
      }
      detail::storeLanes(partial + std::size_t(c) * L, m);
    });
    combine(buf_.rnorm.data(), true);
  }

  // Lanes whose recursive residual meets the tolerance stop.
  void stopConverged(int it) {
    for (int l = 0; l < L; ++l) {
      if (!buf_.active[l]) continue;
      report_.lanes[l].iterations = it;
      if (buf_.rnorm[l] <= s_.tolerance * buf_.bnorm[l]) deactivate(l);
    }
  }

  // The true residual b - A x, for the report.
  void finishReport(const double* b, const double* x) {
    double* r = buf_.r.data();
    A_.template residual<L>(x, b, r);
    infNorm(r, buf_.sums.data(), false);
    if (s_.diagonalScaled) infNorm(r, buf_.rnorm.data(), true);
    else std::copy(buf_.sums.begin(), buf_.sums.end(), buf_.rnorm.begin());
    for (int l = 0; l < L; ++l) {
      LaneReport& lr = report_.lanes[l];
      lr.residualAbsolute = buf_.sums[l];
      if (buf_.bnorm[l] > 0.0) {
        lr.residual = buf_.rnorm[l] / buf_.bnorm[l];
        lr.converged = !lr.breakdown && lr.residual <= s_.tolerance;
      } else {
        lr.residual = 0.0;
        lr.converged = true;
      }
    }
  }

  const Operator A_;
  const Preconditioner& M_;
  PcgBuffers& buf_;
  PcgSettings s_;
  std::int32_t n_;
  std::int32_t chunks_;
  SolveReport report_;
  int activeCount_ = 0;
  Real* rounded_ = nullptr;
};

}  // namespace cagebake::harmonic::multigrid
