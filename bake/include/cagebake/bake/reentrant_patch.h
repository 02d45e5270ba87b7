// A 2x finer grid patch around the cage's re-entrant edges, coupled to the bake grid by
// alternating (multiplicative, overlapping) Schwarz iterations (docs/harmonic.md "Re-entrant
// edges"). Harmonic functions are singular at an edge whose interior dihedral exceeds 180 degrees
// (r^(pi/alpha)), and the grid's error there pollutes the whole solution; solving the patch at
// h/2 and copying its values onto the coarse samples inside it removes most of that error.
//
// One iteration, per block of lanes: the patch's outer ring of fine samples takes the coarse
// solution's trilinear values (interior and band samples, linear-exact), the patch is solved,
// its values at the coarse samples well inside it ("inner" samples) replace the coarse ones,
// and the coarse system is solved again with the inner samples as Dirichlet samples. Every
// sub-problem is a symmetric M-matrix with linear-exact data, so every iterate keeps sum w = 1
// and linear precision to solver accuracy, and w >= 0 wherever the ring values are >= 0.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/exterior_band.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/mgpcg.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

struct ReentrantPatchOptions {
  double minDihedralDegrees = 210.0;  // edges with a larger interior dihedral are refined
  double radius = 6.0;                // coarse voxels around each edge
  double overlap = 2.0;               // coarse voxels between the inner samples and the ring
  int iterations = 1;                 // Schwarz iterations (more did not help, docs/harmonic.md)
  // The patch is skipped when its fine unknowns would exceed this many times the coarse ones.
  double maxFineUnknownsRatio = 1.0;
};

struct Segment {
  Vec3 a, b;
};

// Edges whose interior dihedral angle exceeds minDihedralDegrees, as world segments.
std::vector<Segment> reentrantEdges(const Cage& cage, double minDihedralDegrees);

// The patch's fine-grid machinery, shared by the uniform bake (ReentrantPatch) and the adaptive
// bake (adaptive_patch.h), which give it their coarse data through `indexOf` below.
//
// Samples of the coarse grid `domain` within `radius` voxels of some segment for which
// counted(sample) holds, each counted once (the patch's budget). Dense byte mask over `domain`.
std::int64_t countSamplesNear(const BakeDomain& domain, const std::vector<Segment>& segments, double radius,
                              const std::function<bool(std::int64_t)>& counted);

// The h/2 grid of a patch: its domain starts at the coarse origin (coarse sample s is fine
// sample 2s) and ends options.radius + 2 coarse voxels past the segments; its system input has
// the inside fine samples within options.radius coarse voxels of a segment as unknowns and, as
// Dirichlet samples (input.dirichlet, the *ring*), the inside samples next to them through an
// uncut segment; `values` holds the fine crossings' rows, then one empty row per ring sample
// from ringRowBase on (the caller adds the ring values to the right-hand side). Dense over its box.
struct PatchFineGrid {
  BakeDomain domain;
  harmonic::LaplaceSystemInput input;
  harmonic::BoundaryValues values;
  std::int32_t ringRowBase = 0;
  std::vector<float> distance2;  // per fine sample: squared distance to the nearest segment, coarse voxels (inf far)
};
PatchFineGrid buildPatchFineGrid(const Cage& cage, const BakeDomain& coarse, const std::vector<Segment>& segments,
                                 double tinyTheta, const ReentrantPatchOptions& options);

// Each ring sample's trilinear corners on the coarse lattice (CSR over the ring, in
// input.dirichlet order): indexOf(coarse flat sample) gives the caller's index of a corner's
// value, or -1 where it has none; the remaining weights are renormalised to sum to 1 (so the
// ring value is linear-exact where every used corner is). Throws std::logic_error when a ring
// sample has no corner with a value.
struct PatchRingCorners {
  std::vector<std::int64_t> start{0};
  std::vector<std::int32_t> corner;
  std::vector<double> weight;
  std::int64_t count() const { return std::int64_t(start.size()) - 1; }
  void build(const PatchFineGrid& grid, const std::array<std::int32_t, 3>& coarseDims,
             const std::function<std::int32_t(std::int64_t)>& indexOf);
};

class ReentrantPatch {
 public:
  // The first coarse solve of a refined block stops at this times the bake's residual target:
  // its error only enters the ring values and the final coarse solve, which starts from it and
  // runs to the full target.
  // (10: the ring values' sum over vertices is off by the first solve's error, and the inner
  // samples keep it: max |sum w - 1| on an L prism at 128 3.6e-9 / 8.0e-9 / 4.8e-8 / 4.2e-7 for
  // 1 / 10 / 100 / 1000.)
  static constexpr double kRingResidualScale = 10.0;

  // coarseInput and coarseValues: what the coarse system was built from (coarse.classes, cuts).
  ReentrantPatch(const Cage& cage, const BakeDomain& coarse, const harmonic::LaplaceSystemInput& coarseInput,
                 const harmonic::LaplaceSystem& coarseSystem, const harmonic::BoundaryValues& coarseValues,
                 const harmonic::ValuedSamples& valued, const harmonic::MgpcgOptions& solverOptions,
                 const ReentrantPatchOptions& options);
  ~ReentrantPatch();

  bool empty() const { return innerCount() == 0; }
  std::int64_t fineUnknowns() const;
  std::int64_t innerCount() const { return std::int64_t(inner_.size()); }
  std::int64_t ringCount() const { return ring_.count(); }
  // 8 x the coarse unknowns within the radius (0 without re-entrant edges), and whether that
  // was over the budget (then the patch is empty).
  std::int64_t estimatedFineUnknowns() const { return estimatedFineUnknowns_; }
  bool overBudget() const { return overBudget_; }

  // Improves x (coarse unknowns x lanes, a coarse solution of columns [first, first + lanes),
  // to kRingResidualScale x the target) in place: the result meets the full target. `values`
  // is scratch of valued.size() x lanes. Returns the last coarse solve's report (its iterations
  // are the coarse solve's), each lane merged with its patch solve's (harmonic::keepWorse).
  harmonic::SolveReport improve(std::int32_t first, int lanes, double* x, double* values) const;

 private:
  const harmonic::LaplaceSystem& coarseSystem_;
  const harmonic::BoundaryValues& coarseValues_;
  const harmonic::ValuedSamples& valued_;
  ReentrantPatchOptions options_;
  std::int64_t estimatedFineUnknowns_ = 0;
  bool overBudget_ = false;
  // The fine patch: its system (crossing rows first, then one empty row per ring sample) and
  // each ring sample's trilinear corners (valued index, weight), CSR.
  harmonic::BoundaryValues fineValues_;
  std::unique_ptr<harmonic::LaplaceSystem> fine_;
  std::unique_ptr<harmonic::Mgpcg> fineSolver_;
  std::int32_t ringRowBase_ = 0;
  PatchRingCorners ring_;
  // The coarse system with the inner samples as Dirichlet samples (rows after the coarse ones).
  harmonic::BoundaryValues innerValues_;
  std::unique_ptr<harmonic::LaplaceSystem> outer_;
  std::unique_ptr<harmonic::Mgpcg> outerSolver_;
  std::int32_t innerRowBase_ = 0;
  // Inner sample k: coarse unknown inner_[k], fine unknown innerFine_[k].
  std::vector<std::int32_t> inner_, innerFine_;
  std::vector<std::int32_t> outerOfCoarse_;  // per coarse unknown: its outer unknown, -1 if inner
};

}  // namespace cagebake
