// The harmonic bake pipeline (harmonic_bake.h).
#include "cagebake/bake/harmonic_bake.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/control_handles.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/surface_cells.h"
#include "parallel_buffer.h"
#include "uniform_bake_plan.h"

namespace cagebake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// About the bounding-box centre: with the origin far away (a cage of size 1e-3 at 1e4) the
// terms v0 . (v1 x v2) are ~1e12 and cancel to ~1e-9, so their rounding (~1e-4) would swamp the
// volume and the memory estimate with it (a 4-vertex cage was refused as needing 52 GiB).
double cageVolume(const Cage& cage) {
  const Vec3 c = 0.5 * (cage.boundsMin + cage.boundsMax);
  double v = 0.0;
  for (const auto& t : cage.triangles)
    v += dot(cage.vertices[t[0]] - c, cross(cage.vertices[t[1]] - c, cage.vertices[t[2]] - c));
  return std::fabs(v) / 6.0;
}

double cageArea(const Cage& cage) {
  double a = 0.0;
  for (double x : cage.areas) a += x;
  return a;
}

}  // namespace

int harmonicBlockWidth(const Cage& cage, const HarmonicBakeOptions& options) {
  return harmonic::Mgpcg::kernelWidthAtMost(std::max(1, std::min(options.blockLanes, int(cage.vertexCount()))));
}

namespace {

// The block loop of bakeHarmonic: one lane-vector solve per block of vertices against the plan,
// then its band values, its check sums and its columns for the sink.
class BlockLoop {
 public:
  // The bake-grid vectors (b, x) of one block.
  static double solveVectorBytes(double unknowns, int lanes) { return 2.0 * unknowns * lanes * 8; }
  // The block's values at the valued samples, the sink's column and the running check sums
  // (not the partial bake's per-block sums, 4 more doubles per valued sample).
  static double valuedBufferBytes(double valued, int lanes) { return valued * lanes * 8 + valued * 8 + valued * 32; }

  BlockLoop(const Cage& cage, const HarmonicBakeOptions& options, const detail::UniformBakePlan& plan, HarmonicBake& bake)
      : cage_(cage), options_(options), plan_(plan), bake_(bake), laneWidth_(harmonicBlockWidth(cage, options)),
        valuedCount_(bake.valued.size()), centre_(0.5 * (cage.boundsMin + cage.boundsMax)) {
    // The solve's buffers, first touched in parallel (parallel_buffer.h).
    const auto t0 = std::chrono::steady_clock::now();
    workspace_ = plan.solver().makeWorkspace(laneWidth_);
    detail::parallelAssign(b_, std::size_t(plan.system().unknownCount) * laneWidth_, 0.0);
    detail::parallelAssign(x_, b_.size(), 0.0);
    detail::parallelAssign(values_, valuedCount_ * std::size_t(laneWidth_), 0.0);
    detail::parallelAssign(column_, valuedCount_, 0.0);
    // Running sums for the a-posteriori checks: sum_i w_i and sum_i w_i v_i per interior sample,
    // about the bounding-box centre (linear precision is translation invariant; in absolute
    // coordinates a cage at 1e6 would show ~1e6 x |sum w - 1|, ~1e-3, instead of its ~1e-8).
    detail::parallelAssign(unity_, valuedCount_, 0.0);
    detail::parallelAssign(linear_, 3 * valuedCount_, 0.0);
    bake.vertexReports.resize(cage.vertexCount());
    bake.stats.secondsBuffers = secondsSince(t0);
    if (options.blockSums) {  // the block's partial check sums
      detail::parallelAssign(blockUnity_, valuedCount_, 0.0);
      detail::parallelAssign(blockLinear_, 3 * valuedCount_, 0.0);
    }
  }

  // A partial bake solves the whole-bake blocks that hold a vertex of [firstVertex, lastVertex]
  // (harmonic_bake.h) and gives the sink only the vertices of that range.
  void run(int firstVertex, int lastVertex, const std::function<void(int, const double*, const HarmonicBake&)>& sink) {
    const int vertices = int(cage_.vertexCount());
    for (int first = firstVertex / laneWidth_ * laneWidth_; first <= lastVertex; first += laneWidth_) {
      const int lanes = std::min(laneWidth_, vertices - first);
      const harmonic::SolveReport report = solveBlock(first, lanes);
      addCheckSums(first, lanes);
      for (int l = 0; l < lanes; ++l) {
        if (first + l < firstVertex || first + l > lastVertex) continue;  // solved for its block only
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, valuedCount_, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) column_[i] = values_[i * std::size_t(lanes) + std::size_t(l)];
        });
        sink(first + l, column_.data(), bake_);
      }
      const int done = std::min(first + lanes, lastVertex + 1) - firstVertex, total = lastVertex + 1 - firstVertex;
      if (options_.progress) options_.progress(done, total, report.iterations);
      detail::checkBakeInterrupted(options_, int(100.0 * done / total));
    }
  }

  // The bake's max |sum w - 1| and linear-precision error over the interior valued samples.
  void foldChecks() {
    double unityError = 0.0, linearError = 0.0;
    for (std::size_t i = 0; i < valuedCount_; ++i) {
      if (bake_.valued.kind[i] == harmonic::ValuedKind::Band) continue;
      foldSampleCheck(bake_.domain, bake_.valued.samples[i], centre_, unity_[i], &linear_[3 * i], unityError, linearError);
    }
    bake_.stats.maxUnityError = unityError;
    bake_.stats.maxLinearError = linearError;
  }

 private:
  // Solves block [first, first + lanes), refines it, evaluates its band values into values_
  // and records its reports.
  harmonic::SolveReport solveBlock(int first, int lanes) {
    detail::BlockRefinement* refinement = plan_.refinement();
    auto t0 = std::chrono::steady_clock::now();
    plan_.system().assembleRhs(plan_.boundaryValues(), first, lanes, b_.data());
    // The last, narrower block gets a workspace of its own (zero-padded to a compiled width,
    // with padded copies of b and x); the full one goes first so the two never coexist (the
    // memory estimate counts one workspace at the padded width, and the copies).
    if (lanes != laneWidth_) workspace_.reset();
    else if (!workspace_) workspace_ = plan_.solver().makeWorkspace(laneWidth_);  // freed for the last refinement
    // With a refinement, this solve only gives its ring values and the final coarse solve's
    // starting point, so it stops earlier (docs/harmonic.md "Re-entrant edges").
    harmonic::SolveControl control;
    if (refinement) control.toleranceScale = refinement->coarseToleranceScale();
    harmonic::SolveReport report = lanes == laneWidth_ ? plan_.solver().solve(b_.data(), x_.data(), *workspace_, control)
                                                       : plan_.solver().solve(b_.data(), x_.data(), lanes, control);
    const double blockSeconds = secondsSince(t0);
    bake_.stats.secondsSolve += blockSeconds;
    if (refinement) {
      t0 = std::chrono::steady_clock::now();
      // The refinement's solves have workspaces of their own: this one is idle until the next
      // block, so it is freed now and made again then (peak: one of them at a time, not both).
      workspace_.reset();
      harmonic::SolveReport refined = refinement->improve(first, lanes, x_.data(), values_.data());
      // The final solution's report, with the bake-grid iterations of both coarse solves.
      for (int l = 0; l < lanes; ++l) refined.lanes[std::size_t(l)].iterations += report.lanes[std::size_t(l)].iterations;
      refined.iterations += report.iterations;
      report = std::move(refined);
      bake_.stats.secondsRefine += secondsSince(t0);
    }
    t0 = std::chrono::steady_clock::now();
    bake_.valued.evaluate(plan_.system(), plan_.boundaryValues(), first, lanes, x_.data(), values_.data());
    bake_.stats.secondsBand += secondsSince(t0);
    for (int l = 0; l < lanes; ++l) {
      bake_.vertexReports[std::size_t(first + l)] = report.lanes[std::size_t(l)];
      bake_.stats.maxResidual = std::max(bake_.stats.maxResidual, report.lanes[std::size_t(l)].residual);
    }
    bake_.blocks.push_back({first, lanes, report.iterations, blockSeconds});
    bake_.stats.maxIterations = std::max(bake_.stats.maxIterations, report.iterations);
    return report;
  }

  // The check sums: the block's own (from 0, in lane order), then added to the bake's in block
  // order, so that partial bakes merged block by block give the same bits (harmonic_bake.h).
  void addCheckSums(int first, int lanes) {
    std::vector<Vec3> laneVertex(static_cast<std::size_t>(lanes));
    for (int l = 0; l < lanes; ++l) laneVertex[std::size_t(l)] = cage_.vertices[std::size_t(first + l)] - centre_;
    const bool keepBlock = bool(options_.blockSums);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, valuedCount_, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        double u = 0.0, lx = 0.0, ly = 0.0, lz = 0.0;
        for (int l = 0; l < lanes; ++l) {
          const double w = values_[i * std::size_t(lanes) + std::size_t(l)];
          const Vec3& v = laneVertex[std::size_t(l)];
          u += w;
          lx += w * v.x;
          ly += w * v.y;
          lz += w * v.z;
        }
        if (keepBlock) {
          blockUnity_[i] = u;
          blockLinear_[3 * i] = lx;
          blockLinear_[3 * i + 1] = ly;
          blockLinear_[3 * i + 2] = lz;
        }
        unity_[i] += u;
        linear_[3 * i] += lx;
        linear_[3 * i + 1] += ly;
        linear_[3 * i + 2] += lz;
      }
    });
    if (keepBlock) options_.blockSums(bake_.blocks.back(), blockUnity_.data(), blockLinear_.data(), bake_);
  }

  const Cage& cage_;
  const HarmonicBakeOptions& options_;
  const detail::UniformBakePlan& plan_;
  HarmonicBake& bake_;
  const int laneWidth_;
  const std::size_t valuedCount_;
  const Vec3 centre_;
  harmonic::Mgpcg::WorkspacePtr workspace_;
  detail::Buffer<double> b_, x_, values_, column_, unity_, linear_, blockUnity_, blockLinear_;
};

}  // namespace

namespace {

// Leaves over the valued region (the cage's volume, plus 1.7 leaves per 8 x 8 voxels of surface
// for the band: measured 0.64-1.67 on six cages at 32-128), at most every leaf of the box.
double estimatedValuedLeaves(const Cage& cage, const BakeDomain& domain) {
  const double h = domain.voxelSize;
  double boxLeaves = 1.0;
  for (int k = 0; k < 3; ++k) boxLeaves *= std::ceil(double(domain.dims[std::size_t(k)]) / 8.0);
  return std::min(boxLeaves, cageVolume(cage) / (h * h * h * 512.0) + 1.7 * cageArea(cage) / (h * h * 64.0));
}

}  // namespace

std::size_t estimateBakeTableBytes(const Cage& cage, const BakeDomain& domain) {
  // While the table section is written (writeBakeTable): every weight grid's active values
  // copied out, and the table's rows x V floats, each at most 512 floats per valued leaf and
  // vertex.
  return std::size_t(2.0 * estimatedValuedLeaves(cage, domain) * 512.0 * 4.0 * double(cage.vertexCount()));
}

std::size_t estimateBakeGridBytes(const Cage& cage, const BakeDomain& domain) {
  // Per grid (one per cage vertex, and cage.sdf): OpenVDB leaves (8^3 floats and masks, ~2.2 KB)
  // over the valued region (the cage's volume, plus 1.7 leaves per 8 x 8 voxels of surface for
  // the band: measured 0.64-1.67 on six cages at 32-128), at most every leaf of the box; and
  // the internal nodes a grid allocates whatever it holds: a 32^3 one (32768 slots of 8 bytes
  // and two masks, ~274 KB) per 4096^3 span and a 16^3 one (~34 KB) per 128^3 span of the box. The nodes dominate for many-vertex cages at low
  // resolution (642 vertices at 32: ~0.3 MB of the ~0.55 MB per grid).
  const double h = domain.voxelSize;
  double boxLeaves = 1.0, spans128 = 1.0, spans4096 = 1.0;
  for (int k = 0; k < 3; ++k) {
    boxLeaves *= std::ceil(double(domain.dims[std::size_t(k)]) / 8.0);
    spans128 *= std::ceil(double(domain.dims[std::size_t(k)]) / 128.0);
    spans4096 *= std::ceil(double(domain.dims[std::size_t(k)]) / 4096.0);
  }
  const double leaves = std::min(boxLeaves, cageVolume(cage) / (h * h * h * 512.0) + 1.7 * cageArea(cage) / (h * h * 64.0));
  // Plus ~4 KB per grid for the grid, its tree root, transform and metadata, and 5% for the
  // allocator: a 2562-vertex icosphere at 32 (box-limited leaves) peaked at 1448 MiB against
  // 1478 without them.
  const double perGrid = 1.05 * (leaves * 2200.0 + spans128 * 33800.0 + spans4096 * 274500.0 + 4096.0);
  return std::size_t(perGrid * double(cage.vertexCount() + 1));
}

std::size_t estimateHarmonicBakeBytes(const Cage& cage, const BakeDomain& domain, const HarmonicBakeOptions& options) {
  const double h = domain.voxelSize;
  const double surface = cageArea(cage) / (h * h);
  const double unknowns = cageVolume(cage) / (h * h * h) + surface;
  const double samples = double(domain.sampleCount());
  const double valued = unknowns + 3.0 * surface;
  const int lanes = harmonicBlockWidth(cage, options);
  double bytes = double(estimateVoxelizationBytes(cage, domain));
  bytes += detail::UniformBakePlan::systemBytes(samples, unknowns, surface);
  // The last block, when narrower, gets its own workspace (after the full one is freed); each
  // runs at its compiled width, with padded copies of b and x when that is not its own width
  // (both in estimateBytes).
  const int vertices = int(cage.vertexCount());
  const int last = vertices % lanes == 0 ? lanes : vertices % lanes;
  bytes += double(std::max(harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), lanes),
                           harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), last)));  // hierarchy + workspace
  bytes += BlockLoop::solveVectorBytes(unknowns, lanes);                                    // b, x
  bytes += detail::UniformBakePlan::valuedPlanBytes(samples, valued);
  bytes += BlockLoop::valuedBufferBytes(valued, lanes);                                   // block values, sink, checks
  if (options.refineReentrant && !reentrantEdges(cage, options.reentrant.minDihedralDegrees).empty())
    bytes += detail::UniformBakePlan::refinementBytes(cage, domain, options, samples, unknowns, surface, lanes);
  return std::size_t(bytes);
}

int widestBlockWithin(const Cage& cage, const BakeDomain& domain, HarmonicBakeOptions options, double extraBytes,
                      double limitBytes) {
  const int requested = harmonicBlockWidth(cage, options);
  const int candidates[] = {requested, 16, 8, 4, 1};
  for (int k = 0; k < 5; ++k) {
    if (k > 0 && candidates[k] >= requested) continue;  // after the request, only narrower widths
    options.blockLanes = candidates[k];
    if (double(estimateHarmonicBakeBytes(cage, domain, options)) + extraBytes <= limitBytes) return candidates[k];
  }
  return 0;
}

int highestResolutionWithin(const Cage& cage, const HarmonicBakeOptions& options, double limitBytes) {
  auto fits = [&](int resolution) {
    const BakeDomain domain = makeBakeDomain(cage, resolution, options.margin);
    return widestBlockWithin(cage, domain, options,
                             double(estimateBakeGridBytes(cage, domain) + estimateBakeTableBytes(cage, domain)), limitBytes) > 0;
  };
  int lo = kMinResolution, hi = std::max(options.resolution, kMinResolution);
  if (!fits(lo)) return 0;
  if (fits(hi)) return hi;
  while (hi - lo > 1) {  // fits(lo), !fits(hi): the estimate grows with the resolution
    const int mid = lo + (hi - lo) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  return lo;
}

HarmonicBake bakeHarmonic(const Cage& cage, const HarmonicBakeOptions& options,
                          const std::function<void(int, const double*, const HarmonicBake&)>& sink) {
  if (!(options.tolerance > 0.0) || !(options.residualFactor > 0.0))
    throw std::invalid_argument("tolerance must be > 0");
  if (options.blockLanes < 1 || options.blockLanes > 64) throw std::invalid_argument("blockLanes must be in [1, 64]");
  HarmonicBake bake;
  bake.domain = makeBakeDomain(cage, options.resolution, options.margin);
  bake.stats.estimatedBytes = estimateHarmonicBakeBytes(cage, bake.domain, options);
  bake.stats.samples = bake.domain.sampleCount();
  const detail::UniformBakePlan plan(cage, options, bake);
  const int vertices = int(cage.vertexCount());
  const int lastVertex = options.lastVertex < 0 ? vertices - 1 : std::min(options.lastVertex, vertices - 1);
  const int firstVertex = std::max(0, options.firstVertex);
  if (firstVertex > lastVertex) throw std::invalid_argument("empty vertex range");
  BlockLoop loop(cage, options, plan, bake);
  loop.run(firstVertex, lastVertex, sink);
  loop.foldChecks();
  return bake;
}

}  // namespace cagebake
