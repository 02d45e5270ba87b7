// The multigrid level hierarchy of a Laplace system (mgpcg.h "Preconditioner", docs/harmonic.md
// "Solver structure"): level 0 is the system itself; level l+1 is the 2x2x2 coarsening of level
// l's active cells with the plain 7-point stencil at the coarse spacing plus the coarse boundary
// terms; built until a level has <= maxCoarsestUnknowns cells. Also the inter-level transfers:
// cell-centred trilinear prolongation P (weights 27, 9, 3, 1 / 64 from the 8 nearest coarse
// cells) and restriction R = P^T / 8, as lane kernels.
//
// Independent of the right-hand sides and of OpenVDB; built once per solver, read-only after.
#pragma once

#include "multigrid_level.h"

#include "cagebake/bake/laplace_system.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace cagebake::harmonic::multigrid {

// Trilinear weight of parent k (bit a of k set: the neighbour coarse cell along axis a).
constexpr double kParentWeight[8] = {27.0 / 64, 9.0 / 64, 9.0 / 64, 3.0 / 64, 9.0 / 64, 3.0 / 64, 3.0 / 64, 1.0 / 64};

struct HierarchyOptions {
  std::int32_t maxCoarsestUnknowns = 64;  // >= 1
  // Weight of diag(R E P) on the coarse diagonals (mgpcg.h MgpcgOptions::coarseBoundaryWeight).
  double coarseBoundaryWeight = 2.0;
  // The smoother's relaxation factor: each level's wInvDiag = relaxation / A_ii.
  double relaxation = 1.3;
};

class MultigridHierarchy {
 public:
  // The system must outlive the hierarchy (level 0 reads its neighbour and diagonal tables).
  MultigridHierarchy(const LaplaceSystem& system, const HierarchyOptions& options);

  int size() const { return static_cast<int>(levels_.size()); }
  const MultigridLevel& level(int l) const { return *levels_[std::size_t(l)]; }
  const MultigridLevel& finest() const { return *levels_.front(); }
  const MultigridLevel& coarsest() const { return *levels_.back(); }
  std::size_t bytes() const;

 private:
  std::vector<std::unique_ptr<MultigridLevel>> levels_;
};

// bc = R res: the coarse level `coarse`'s right-hand side from the finer level's residual.
template <int L>
void restrictResidual(const MultigridLevel& coarse, const VReal* res, VReal* bc) {
  using V = Lanes<L, VReal>;
  forCells(coarse.n, [&](std::int32_t I0, std::int32_t I1) {
    V ri;
    for (std::int32_t I = I0; I < I1; ++I) {
      V acc = {};
      for (std::int64_t e = coarse.childStart[I]; e < coarse.childStart[std::size_t(I) + 1]; ++e) {
        const VReal w = kParentWeight[coarse.childSlot[e]] * 0.125;
        detail::loadLanes(ri, res + std::size_t(coarse.child[e]) * L);
        acc += w * ri;
      }
      detail::storeLanes(bc + std::size_t(I) * L, acc);
    }
  });
}

// x += P xc on the level `fine` (xc: the next coarser level's correction).
template <int L>
void prolongAdd(const MultigridLevel& fine, const VReal* xc, VReal* x) {
  using V = Lanes<L, VReal>;
  forCells(fine.n, [&](std::int32_t i0, std::int32_t i1) {
    V xp, xi;
    for (std::int32_t i = i0; i < i1; ++i) {
      V acc = {};
      for (int k = 0; k < 8; ++k) {
        const std::int32_t P = fine.parent[8 * std::size_t(i) + k];
        if (P < 0) continue;
        const VReal w = kParentWeight[k];
        detail::loadLanes(xp, xc + std::size_t(P) * L);
        acc += w * xp;
      }
      detail::loadLanes(xi, x + std::size_t(i) * L);
      xi += acc;
      detail::storeLanes(x + std::size_t(i) * L, xi);
    }
  });
}

}  // namespace cagebake::harmonic::multigrid
