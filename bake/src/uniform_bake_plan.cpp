// The uniform bake's plan (uniform_bake_plan.h).
#include "uniform_bake_plan.h"

#include <chrono>

#include "cagebake/bake/control_handles.h"
#include "cagebake/bake/reentrant_patch.h"
#include "cagebake/bake/surface_cells.h"

namespace cagebake::detail {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The refined patch around re-entrant edges (reentrant_patch.h) as a block refinement.
class ReentrantRefinement final : public BlockRefinement {
 public:
  explicit ReentrantRefinement(std::unique_ptr<ReentrantPatch> patch) : patch_(std::move(patch)) {}
  double coarseToleranceScale() const override { return ReentrantPatch::kRingResidualScale; }
  harmonic::SolveReport improve(int first, int lanes, double* x, double* values) override {
    return patch_->improve(first, lanes, x, values);
  }

 private:
  std::unique_ptr<ReentrantPatch> patch_;
};

CageVoxelization voxelizeForBake(const Cage& cage, const HarmonicBakeOptions& options, HarmonicBake& bake) {
  const auto t0 = std::chrono::steady_clock::now();
  CageVoxelization vox = voxelizeCage(cage, bake.domain, options.tinyTheta);
  bake.stats.insideSamples = vox.insideSamples;
  bake.stats.repairedSegments = vox.repairedSegments;
  bake.stats.crossings = vox.boundaryValues.rows();
  if (options.handles)
    bake.stats.handleSamples = addHandleSamples(cage, *options.handles, vox, options.handlesPath, bake.stats.handleMinValue);
  bake.stats.secondsVoxelize = secondsSince(t0);
  checkBakeInterrupted(options, 0);
  return vox;
}

}  // namespace

void checkBakeInterrupted(const HarmonicBakeOptions& options, int percent) {
  if (options.interrupter && options.interrupter->wasInterrupted(percent)) throw Cancelled("bake cancelled");
}

UniformBakePlan::UniformBakePlan(const Cage& cage, const HarmonicBakeOptions& options, HarmonicBake& bake)
    : vox_(voxelizeForBake(cage, options, bake)) {
  const auto t0 = std::chrono::steady_clock::now();
  system_ = harmonic::buildLaplaceSystem(vox_.system);
  harmonic::MgpcgOptions mg;
  mg.tolerance = options.tolerance * options.residualFactor;
  mg.maxIterations = options.maxIterations;
  solver_ = std::make_unique<harmonic::Mgpcg>(system_, mg);
  planValued(cage, bake);
  if (options.refineReentrant && !options.handles) planRefinement(cage, options, mg, bake);
  releasePlanningArrays();
  HarmonicBakeStats& s = bake.stats;
  s.unknowns = system_.unknownCount;
  s.dirichletSamples = std::int64_t(system_.dirichlet.size());
  recordBandCounts(bake.valued, s);
  s.cuts = system_.cutCount;
  s.levels = solver_->levelCount();
  s.secondsSystem = secondsSince(t0);
  checkBakeInterrupted(options, 0);
}

UniformBakePlan::~UniformBakePlan() = default;

double UniformBakePlan::refinementBytes(const Cage& cage, const BakeDomain& domain, const HarmonicBakeOptions& options,
                                        double samples, double unknowns, double surface, int lanes) {
  // The refined patch (reentrant_patch.h), at most: the coarse system again with its inputs,
  // hierarchy, per-solve workspace and vectors (the outer solve); the fine patch, whose unknowns
  // the budget caps at maxFineUnknownsRatio x the coarse ones, as much per unknown; the fine
  // voxelisation (8 x the samples, 4 x the crossings) with its distance and cut masks.
  const double solve = samples * 6 + unknowns * 48 + surface * 3 * 2 * 36 +
                       double(harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), lanes)) + 2.0 * unknowns * lanes * 8;
  BakeDomain fine = domain;
  fine.voxelSize *= 0.5;
  for (auto& d : fine.dims) d = 2 * d - 1;
  return solve * (1.0 + options.reentrant.maxFineUnknownsRatio) + double(estimateVoxelizationBytes(cage, fine)) +
         double(fine.sampleCount()) * 11;
}

void UniformBakePlan::planValued(const Cage& cage, HarmonicBake& bake) {
  const std::vector<std::uint8_t> clipped = surfaceCellCorners(cage, bake.domain);
  const std::vector<harmonic::WallCut> walls = wallCuts(vox_, cage);
  bake.valued = harmonic::planValuedSamples(system_, vox_.system.cuts, 2, &clipped, &walls);
}

// It only improves the accuracy, so a patch that cannot be built (memory) leaves the plain
// solution.
void UniformBakePlan::planRefinement(const Cage& cage, const HarmonicBakeOptions& options,
                                     const harmonic::MgpcgOptions& mg, HarmonicBake& bake) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto patch = std::make_unique<ReentrantPatch>(cage, bake.domain, vox_.system, system_, vox_.boundaryValues,
                                                  bake.valued, mg, options.reentrant);
    bake.stats.refinedUnknowns = patch->fineUnknowns();
    bake.stats.refinedSamples = patch->innerCount();
    bake.stats.refinementOverBudget = patch->overBudget();
    if (!patch->empty()) refinement_ = std::make_unique<ReentrantRefinement>(std::move(patch));
  } catch (const std::exception& e) {  // bad_alloc, or a patch system that fails its checks
    refinement_.reset();
    bake.stats.refinedUnknowns = bake.stats.refinedSamples = 0;
    bake.stats.refinementError = e.what();
  }
  bake.stats.secondsRefine += secondsSince(t0);
}

// What only the planning needed: the cuts, the sample classes and the axis crossings (the
// boundary values stay, for the right-hand sides and the band).
void UniformBakePlan::releasePlanningArrays() {
  std::vector<harmonic::Cut>().swap(vox_.system.cuts);
  std::vector<harmonic::SampleClass>().swap(vox_.system.classes);
  for (auto& ax : vox_.axes) {
    std::vector<AxisCrossing>().swap(ax.crossings);
    std::vector<std::int64_t>().swap(ax.lineStart);
  }
}

}  // namespace cagebake::detail
