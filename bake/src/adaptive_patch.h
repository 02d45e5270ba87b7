// The uniform bake's 2x re-entrant patch (reentrant_patch.h, docs/harmonic.md "Re-entrant
// edges"), ported to the adaptive bake's composite system (docs/harmonic.md "Adaptive bake:
// re-entrant patch"). The adaptive layout is level 0 near re-entrant edges (graded demand, and
// this patch's own level-0 demand), so the patch lives in level 0 exactly as it lives in the
// uniform grid:
//
// One Schwarz iteration per block of lanes: the patch's ring of h/2 samples takes the composite
// solution's trilinear values on the level-0 lattice (composite node values, and for corners
// outside the cage the exterior band's values: what `bind` reads there; linear-exact, sum 1);
// the patch is solved at h/2 (the uniform Mgpcg); its values at the level-0 Free nodes within
// radius - overlap of an edge (the *inner* nodes) become Dirichlet values of a second composite
// system (the same layout, those nodes Dirichlet), which is solved warm from the first solution.
// Each sub-problem is SPD with linear-exact data summing to 1, so sum w = 1 and linear precision
// hold at every node as before; values stay continuous across level interfaces (the second
// system is a composite system on the same layout; the inner nodes are deep inside level 0).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "adaptive_layout.h"
#include "cagebake/bake/exterior_band.h"
#include "cagebake/bake/mgpcg.h"
#include "cagebake/bake/reentrant_patch.h"
#include "composite_mgpcg.h"
#include "composite_prolongation.h"
#include "composite_system.h"
#include "sparse_voxelizer.h"

namespace cagebake {

// Level-0 demand (adaptive_layout.h) that keeps every cell within the patch's reach (radius + 3
// coarse voxels: the ring and its corners' cells) of a segment at level 0; empty when
// `gradedLevel0Voxels` (the graded demand's own level-0 reach, c x 4) already covers it.
std::vector<harmonic::LevelDemand> adaptivePatchDemand(const std::vector<Segment>& segments, const BakeDomain& domain,
                                                       const ReentrantPatchOptions& options, double gradedLevel0Voxels,
                                                       int maxLevels);

class AdaptivePatch {
 public:
  // Builds the patch for the re-entrant edges `segments` (world units): the fine grid, the ring's
  // corners (composite node or band value), the inner nodes and the second composite system with
  // its hierarchy (mgLevels as the bake's). Empty (empty()) without segments, over the budget
  // (options.maxFineUnknownsRatio x the composite unknowns), or without inner nodes. Reads vox's
  // classes (which must still be held) only here. Throws std::logic_error when a ring corner
  // inside the cage is not a level-0 node (a layout without the patch's demand), and what
  // buildLaplaceSystem / buildCompositeSystem throw; the bake then keeps the plain solution.
  AdaptivePatch(const Cage& cage, const BakeDomain& domain, const std::vector<Segment>& segments,
                const SparseCageVoxelization& vox, const harmonic::AdaptiveLayout& layout,
                const harmonic::CompositeSystem& system, const harmonic::ValuedSamples& valued, int mgLevels,
                const ReentrantPatchOptions& options);
  ~AdaptivePatch();

  bool empty() const { return inner_.empty(); }
  bool overBudget() const { return overBudget_; }
  std::int64_t estimatedFineUnknowns() const { return estimatedFineUnknowns_; }
  std::int64_t fineUnknowns() const { return fine_ ? fine_->unknownCount : 0; }
  std::int64_t innerCount() const { return std::int64_t(inner_.size()); }
  std::int64_t ringCount() const { return ring_.count(); }
  std::int64_t outerUnknowns() const { return outer_.unknownCount; }

  // What the patch holds after construction (measured by its arrays) and, for `lanes`, what
  // prepare() and improve() allocate: both solvers (estimateBytes) and the block vectors.
  double heldBytes() const;
  double solveBytes(int lanes) const;
  // Makes the two solvers (before the first improve()).
  void prepare(const harmonic::MgpcgOptions& fineOptions, const harmonic::CompositeMgpcgOptions& outerOptions);

  // x: the composite solution (#U x lanes) of columns [first, first + lanes), solved to
  // kRingResidualScale x the target; nodeValues (nodes x lanes) and band (valued x lanes) its
  // expanded node values and band values. Replaces x by the refined solution (full target).
  // Returns the second solve's report, each lane merged with the patch's (keepWorse).
  harmonic::SolveReport improve(std::int32_t first, int lanes, double* x, const double* nodeValues,
                                const double* band) const;

 private:
  std::int32_t unknownCount_ = 0;  // the bake's composite unknowns
  std::int64_t estimatedFineUnknowns_ = 0;
  bool overBudget_ = false;
  std::int32_t nodeCount_ = 0;  // ring corner index < nodeCount_: a node, else nodeCount_ + valued index
  // The fine patch (crossing rows, then one empty row per ring sample).
  harmonic::BoundaryValues fineValues_;
  std::unique_ptr<harmonic::LaplaceSystem> fine_;
  std::unique_ptr<harmonic::Mgpcg> fineSolver_;
  std::int32_t ringRowBase_ = 0;
  PatchRingCorners ring_;
  // Inner node k: composite unknown inner_[k], fine unknown innerFine_[k]; the second system
  // (inner nodes Dirichlet, rows innerRowBase_ + k after the crossings' rows).
  std::vector<std::int32_t> inner_, innerFine_;
  std::int32_t innerRowBase_ = 0;
  harmonic::BoundaryValues innerValues_;  // the bake's boundary values, then one empty row per inner node
  harmonic::CompositeSystem outer_;
  harmonic::CompositeHierarchy outerHierarchy_;
  std::unique_ptr<harmonic::CompositeMgpcg> outerSolver_;
  std::vector<std::int32_t> outerOfUnknown_;  // per composite unknown: its outer unknown, -1 if inner
};

}  // namespace cagebake
