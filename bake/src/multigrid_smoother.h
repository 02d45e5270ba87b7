// The V-cycle's smoother policies (mgpcg.h Smoother, docs/harmonic.md "Smoother"): what one
// level does before the coarse correction (pre, from x = 0) and after it (post: the pre steps
// in reverse order, its adjoint, so the V-cycle stays symmetric). Each step is
// x += B_k (b - A x) with B_k diagonal (w D^-1 on the cells it updates).
//
// A policy is a class with
//   template <int L> void pre(const MultigridLevel&, const VReal* b, SmootherState&) const;
//   template <int L> void post(const MultigridLevel&, const VReal* b, SmootherState&) const;
// (the interface a per-level smoother of a composite grid would implement too).
#pragma once

#include "multigrid_level.h"

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace cagebake::harmonic::multigrid {

// A level's smoother buffers: x holds the iterate (in and out), spare a second #cells x L
// vector and tmp #boundary x L (both only for Jacobi, which is not in place).
struct SmootherState {
  VReal* x = nullptr;
  VReal* spare = nullptr;
  VReal* tmp = nullptr;
};

struct SmootherSchedule {
  int fullSweeps = 2;
  int boundarySweeps = 0;
};

// out_i = x_i + w_i (b - A x)_i on the given cells (cells == nullptr: cells 0..count-1). With
// out == x it runs in place: Gauss-Seidel on one colour (colourSweep); else damped Jacobi.
template <int L>
void relaxCells(const MultigridLevel& lv, const VReal* b, const std::int32_t* cells, std::int32_t count, const VReal* x, VReal* out) {
  using V = Lanes<L, VReal>;
  forCells(count, [&](std::int32_t k0, std::int32_t k1) {
    V ax, xi, bi;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::int32_t i = cells ? cells[k] : k;
      applyRow<L>(lv, x, i, ax);
      const VReal w = lv.wInvDiag[i];
      const std::size_t o = std::size_t(i) * L;
      detail::loadLanes(xi, x + o);
      detail::loadLanes(bi, b + o);
      xi += w * (bi - ax);
      detail::storeLanes(out + o, xi);
    }
  });
}

// Full damped-Jacobi sweep: out = x + w D^-1 (b - A x).
template <int L>
void jacobiSweep(const MultigridLevel& lv, const VReal* b, const VReal* x, VReal* out) {
  relaxCells<L>(lv, b, nullptr, lv.n, x, out);
}

// Damped Jacobi over the boundary cells only (the corrections staged in tmp, then added).
template <int L>
void boundaryJacobiSweep(const MultigridLevel& lv, const VReal* b, VReal* x, VReal* tmp) {
  using V = Lanes<L, VReal>;
  const std::int32_t nb = static_cast<std::int32_t>(lv.boundary.size());
  forCells(nb, [&](std::int32_t k0, std::int32_t k1) {
    V ax, bi;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::int32_t i = lv.boundary[k];
      applyRow<L>(lv, x, i, ax);
      const VReal w = lv.wInvDiag[i];
      detail::loadLanes(bi, b + std::size_t(i) * L);
      detail::storeLanes(tmp + std::size_t(k) * L, V(w * (bi - ax)));
    }
  });
  forCells(nb, [&](std::int32_t k0, std::int32_t k1) {
    V xi, t;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::size_t o = std::size_t(lv.boundary[k]) * L;
      detail::loadLanes(xi, x + o);
      detail::loadLanes(t, tmp + std::size_t(k) * L);
      xi += t;
      detail::storeLanes(x + o, xi);
    }
  });
}

// (Over-relaxed) Gauss-Seidel on one colour, in place: its cells' neighbours all have the
// other colour.
template <int L>
void colourSweep(const MultigridLevel& lv, const VReal* b, const std::vector<std::int32_t>& cells, VReal* x) {
  relaxCells<L>(lv, b, cells.data(), static_cast<std::int32_t>(cells.size()), x, x);
}

// x = w D^-1 b on the given cells (cells == nullptr: cells 0..count-1; zero: x = 0 there), the
// first sweep from x = 0.
template <int L>
void scaledCopy(const MultigridLevel& lv, const VReal* b, const std::int32_t* cells, std::int32_t count, bool zero, VReal* x) {
  using V = Lanes<L, VReal>;
  forCells(count, [&](std::int32_t k0, std::int32_t k1) {
    V bi;
    for (std::int32_t k = k0; k < k1; ++k) {
      const std::int32_t i = cells ? cells[k] : k;
      const VReal w = zero ? VReal(0) : lv.wInvDiag[i];
      const std::size_t o = std::size_t(i) * L;
      detail::loadLanes(bi, b + o);
      detail::storeLanes(x + o, V(w * bi));
    }
  });
}

// Red-black Gauss-Seidel (symmetric SOR): pre = the even colour, then the odd one, fullSweeps
// times, then boundarySweeps such sweeps over the boundary cells; post = the same in reverse.
class RedBlackGaussSeidelSmoother {
 public:
  explicit RedBlackGaussSeidelSmoother(const SmootherSchedule& s) : s_(s) {}

  template <int L>
  void pre(const MultigridLevel& lv, const VReal* b, SmootherState& st) const {
    if (s_.fullSweeps > 0) {
      // The first colour's first half sweep sees only zeros: x = w D^-1 b there, 0 elsewhere.
      for (int c = 0; c < 2; ++c) scaledCopy<L>(lv, b, lv.colour[c].data(), static_cast<std::int32_t>(lv.colour[c].size()), c != 0, st.x);
      colourSweep<L>(lv, b, lv.colour[1], st.x);
      for (int s = 1; s < s_.fullSweeps; ++s) {
        colourSweep<L>(lv, b, lv.colour[0], st.x);
        colourSweep<L>(lv, b, lv.colour[1], st.x);
      }
    } else {
      std::fill(st.x, st.x + std::size_t(lv.n) * L, VReal(0));
    }
    for (int s = 0; s < s_.boundarySweeps; ++s) {
      colourSweep<L>(lv, b, lv.boundaryColour[0], st.x);
      colourSweep<L>(lv, b, lv.boundaryColour[1], st.x);
    }
  }

  template <int L>
  void post(const MultigridLevel& lv, const VReal* b, SmootherState& st) const {
    for (int s = 0; s < s_.boundarySweeps; ++s) {
      colourSweep<L>(lv, b, lv.boundaryColour[1], st.x);
      colourSweep<L>(lv, b, lv.boundaryColour[0], st.x);
    }
    for (int s = 0; s < s_.fullSweeps; ++s) {
      colourSweep<L>(lv, b, lv.colour[1], st.x);
      colourSweep<L>(lv, b, lv.colour[0], st.x);
    }
  }

 private:
  SmootherSchedule s_;
};

// Damped Jacobi (omega): fullSweeps sweeps (the first from x = 0 is w D^-1 b), then
// boundarySweeps over the boundary cells; post = the same in reverse. Swaps st.x and st.spare.
class DampedJacobiSmoother {
 public:
  explicit DampedJacobiSmoother(const SmootherSchedule& s) : s_(s) {}

  template <int L>
  void pre(const MultigridLevel& lv, const VReal* b, SmootherState& st) const {
    if (s_.fullSweeps > 0) {
      scaledCopy<L>(lv, b, nullptr, lv.n, false, st.x);
      for (int s = 1; s < s_.fullSweeps; ++s) sweep<L>(lv, b, st);
    } else {
      std::fill(st.x, st.x + std::size_t(lv.n) * L, VReal(0));
    }
    for (int s = 0; s < s_.boundarySweeps; ++s) boundaryJacobiSweep<L>(lv, b, st.x, st.tmp);
  }

  template <int L>
  void post(const MultigridLevel& lv, const VReal* b, SmootherState& st) const {
    for (int s = 0; s < s_.boundarySweeps; ++s) boundaryJacobiSweep<L>(lv, b, st.x, st.tmp);
    for (int s = 0; s < s_.fullSweeps; ++s) sweep<L>(lv, b, st);
  }

 private:
  template <int L>
  static void sweep(const MultigridLevel& lv, const VReal* b, SmootherState& st) {
    jacobiSweep<L>(lv, b, st.x, st.spare);
    std::swap(st.x, st.spare);
  }
  SmootherSchedule s_;
};

}  // namespace cagebake::harmonic::multigrid
