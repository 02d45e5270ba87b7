// The uniform bake's plan (harmonic_bake.h, `bakeHarmonic`): the voxelisation, the cut-cell
// system, its solver, the valued samples and the refinement a block's solve may apply. It is
// built once; the block loop (harmonic_bake.cpp) then solves blocks of vertices against it.
#pragma once

#include <memory>

#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/mgpcg.h"

namespace cagebake::detail {

// The interrupter's safe points: between phases and blocks, never inside a solve. Throws
// Cancelled when the interrupter says so.
void checkBakeInterrupted(const HarmonicBakeOptions& options, int percent);

// What improves a block's bake-grid solution after its solve (the re-entrant patch,
// reentrant_patch.h, is the one implementation).
class BlockRefinement {
 public:
  virtual ~BlockRefinement() = default;
  // The bake-grid solve before improve() stops this many times above the residual target.
  virtual double coarseToleranceScale() const = 0;
  // x: the bake-grid solution of vertices [first, first + lanes) (unknowns x lanes), improved in
  // place to the full target; values: scratch of valued samples x lanes. Returns the final
  // solve's report.
  virtual harmonic::SolveReport improve(int first, int lanes, double* x, double* values) = 0;
};

class UniformBakePlan {
 public:
  // Builds the plan and fills bake's domain, valued samples and planning statistics (its
  // seconds included). Throws Cancelled (interrupter) and what the voxeliser and the system
  // throw for a cage they refuse; a refinement that cannot be built is left out and its
  // error recorded in bake.stats.refinementError.
  UniformBakePlan(const Cage& cage, const HarmonicBakeOptions& options, HarmonicBake& bake);
  ~UniformBakePlan();
  UniformBakePlan(const UniformBakePlan&) = delete;
  UniformBakePlan& operator=(const UniformBakePlan&) = delete;

  // The memory model of the plan's parts (estimateHarmonicBakeBytes adds them up), from the
  // expected samples of the box, unknowns, surface voxels and valued samples:
  // the system (classes, rows, boundary values);
  static double systemBytes(double samples, double unknowns, double surface) {
    return samples * 5 + unknowns * (8 + 24 + 8 + 8) + surface * 3 * 2 * 12;
  }
  // the band plan and the clipped cells (planValued);
  static double valuedPlanBytes(double samples, double valued) { return samples * 7 + valued * 40; }
  // the refinement at most (planRefinement), for blocks of `lanes`.
  static double refinementBytes(const Cage& cage, const BakeDomain& domain, const HarmonicBakeOptions& options,
                                double samples, double unknowns, double surface, int lanes);

  const harmonic::LaplaceSystem& system() const { return system_; }
  const harmonic::BoundaryValues& boundaryValues() const { return vox_.boundaryValues; }
  const harmonic::Mgpcg& solver() const { return *solver_; }
  BlockRefinement* refinement() const { return refinement_.get(); }

 private:
  void planValued(const Cage& cage, HarmonicBake& bake);
  void planRefinement(const Cage& cage, const HarmonicBakeOptions& options, const harmonic::MgpcgOptions& mg,
                      HarmonicBake& bake);
  void releasePlanningArrays();

  CageVoxelization vox_;
  harmonic::LaplaceSystem system_;
  std::unique_ptr<harmonic::Mgpcg> solver_;
  std::unique_ptr<BlockRefinement> refinement_;
};

}  // namespace cagebake::detail
