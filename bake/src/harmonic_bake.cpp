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

namespace cagebake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The interrupter's safe points: between phases and blocks, never inside a solve.
void checkInterrupted(const HarmonicBakeOptions& options, int percent) {
  if (options.interrupter && options.interrupter->wasInterrupted(percent)) throw Cancelled("bake cancelled");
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
  bytes += samples * 5 + unknowns * (8 + 24 + 8 + 8) + surface * 3 * 2 * 12;             // the system
  // The last block, when narrower, gets its own workspace (after the full one is freed); each
  // runs at its compiled width, with padded copies of b and x when that is not its own width
  // (both in estimateBytes).
  const int vertices = int(cage.vertexCount());
  const int last = vertices % lanes == 0 ? lanes : vertices % lanes;
  bytes += double(std::max(harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), lanes),
                           harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), last)));  // hierarchy + workspace
  bytes += 2.0 * unknowns * lanes * 8;                                                      // b, x
  bytes += samples * 7 + valued * 40;                                                     // band plan, clipped cells
  bytes += valued * lanes * 8 + valued * 8 + valued * 32;                                 // block values, sink, checks
  if (options.refineReentrant && !reentrantEdges(cage, options.reentrant.minDihedralDegrees).empty()) {
    // The refined patch (reentrant_patch.h), at most: the coarse system again with its inputs,
    // hierarchy, per-solve workspace and vectors (the outer solve); the fine patch, whose unknowns
    // the budget caps at maxFineUnknownsRatio x the coarse ones, as much per unknown; the fine
    // voxelisation (8 x the samples, 4 x the crossings) with its distance and cut masks.
    const double solve = samples * 6 + unknowns * 48 + surface * 3 * 2 * 36 +
                         double(harmonic::Mgpcg::estimateBytes(std::int64_t(unknowns), lanes)) + 2.0 * unknowns * lanes * 8;
    BakeDomain fine = domain;
    fine.voxelSize *= 0.5;
    for (auto& d : fine.dims) d = 2 * d - 1;
    bytes += solve * (1.0 + options.reentrant.maxFineUnknownsRatio) + double(estimateVoxelizationBytes(cage, fine)) +
             double(fine.sampleCount()) * 11;
  }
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

  auto t0 = std::chrono::steady_clock::now();
  CageVoxelization vox = voxelizeCage(cage, bake.domain, options.tinyTheta);
  bake.stats.insideSamples = vox.insideSamples;
  bake.stats.repairedSegments = vox.repairedSegments;
  bake.stats.crossings = vox.boundaryValues.rows();
  if (options.handles)
    bake.stats.handleSamples = addHandleSamples(cage, *options.handles, vox, options.handlesPath, bake.stats.handleMinValue);
  bake.stats.secondsVoxelize = secondsSince(t0);
  checkInterrupted(options, 0);

  t0 = std::chrono::steady_clock::now();
  const harmonic::LaplaceSystem system = harmonic::buildLaplaceSystem(vox.system);
  harmonic::MgpcgOptions mg;
  mg.tolerance = options.tolerance * options.residualFactor;
  mg.maxIterations = options.maxIterations;
  const harmonic::Mgpcg solver(system, mg);
  {
    const std::vector<std::uint8_t> clipped = surfaceCellCorners(cage, bake.domain);
    const std::vector<harmonic::WallCut> walls = wallCuts(vox, cage);
    bake.valued = harmonic::planValuedSamples(system, vox.system.cuts, 2, &clipped, &walls);
  }
  // The refined patch around re-entrant edges (reentrant_patch.h). It only improves the
  // accuracy, so a patch that cannot be built (memory) leaves the plain solution.
  std::unique_ptr<ReentrantPatch> patch;
  if (options.refineReentrant && !options.handles) {
    const auto tr = std::chrono::steady_clock::now();
    try {
      patch = std::make_unique<ReentrantPatch>(cage, bake.domain, vox.system, system, vox.boundaryValues, bake.valued, mg,
                                               options.reentrant);
      bake.stats.refinedUnknowns = patch->fineUnknowns();
      bake.stats.refinedSamples = patch->innerCount();
      bake.stats.refinementOverBudget = patch->overBudget();
      if (patch->empty()) patch.reset();
    } catch (const std::exception& e) {  // bad_alloc, or a patch system that fails its checks
      patch.reset();
      bake.stats.refinedUnknowns = bake.stats.refinedSamples = 0;
      bake.stats.refinementError = e.what();
    }
    bake.stats.secondsRefine += secondsSince(tr);
  }
  std::vector<harmonic::Cut>().swap(vox.system.cuts);
  std::vector<harmonic::SampleClass>().swap(vox.system.classes);
  for (auto& ax : vox.axes) {
    std::vector<AxisCrossing>().swap(ax.crossings);
    std::vector<std::int64_t>().swap(ax.lineStart);
  }
  bake.stats.unknowns = system.unknownCount;
  bake.stats.dirichletSamples = std::int64_t(system.dirichlet.size());
  bake.stats.bandSamples = bake.valued.bandSamples;
  bake.stats.unresolvedBand = bake.valued.unresolvedBand;
  bake.stats.averagedBand = bake.valued.averagedBand;
  bake.stats.thinGhostBand = bake.valued.thinGhostBand;
  bake.stats.wallBand = bake.valued.wallBand;
  bake.stats.planeBand = bake.valued.planeBand;
  bake.stats.cuts = system.cutCount;
  bake.stats.levels = solver.levelCount();
  bake.stats.secondsSystem = secondsSince(t0);
  checkInterrupted(options, 0);

  const int vertices = int(cage.vertexCount());
  const int laneWidth = harmonicBlockWidth(cage, options);
  const std::size_t valuedCount = bake.valued.size();
  // The solve's buffers, first touched in parallel (parallel_buffer.h).
  t0 = std::chrono::steady_clock::now();
  auto workspace = solver.makeWorkspace(laneWidth);
  detail::Buffer<double> b, x, values, column, unity, linear;
  detail::parallelAssign(b, std::size_t(system.unknownCount) * laneWidth, 0.0);
  detail::parallelAssign(x, b.size(), 0.0);
  detail::parallelAssign(values, valuedCount * std::size_t(laneWidth), 0.0);
  detail::parallelAssign(column, valuedCount, 0.0);
  // Running sums for the a-posteriori checks: sum_i w_i and sum_i w_i v_i per interior sample,
  // about the bounding-box centre (linear precision is translation invariant; in absolute
  // coordinates a cage at 1e6 would show ~1e6 x |sum w - 1|, ~1e-3, instead of its ~1e-8).
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  detail::parallelAssign(unity, valuedCount, 0.0);
  detail::parallelAssign(linear, 3 * valuedCount, 0.0);
  bake.vertexReports.resize(std::size_t(vertices));
  bake.stats.secondsBuffers = secondsSince(t0);

  // A partial bake solves the whole-bake blocks that hold a vertex of its range (harmonic_bake.h).
  const int lastVertex = options.lastVertex < 0 ? vertices - 1 : std::min(options.lastVertex, vertices - 1);
  const int firstVertex = std::max(0, options.firstVertex);
  if (firstVertex > lastVertex) throw std::invalid_argument("empty vertex range");
  detail::Buffer<double> blockUnity, blockLinear;  // the block's partial check sums (blockSums)
  if (options.blockSums) {
    detail::parallelAssign(blockUnity, valuedCount, 0.0);
    detail::parallelAssign(blockLinear, 3 * valuedCount, 0.0);
  }
  for (int first = firstVertex / laneWidth * laneWidth; first <= lastVertex; first += laneWidth) {
    const int lanes = std::min(laneWidth, vertices - first);
    t0 = std::chrono::steady_clock::now();
    system.assembleRhs(vox.boundaryValues, first, lanes, b.data());
    // The last, narrower block gets a workspace of its own (zero-padded to a compiled width,
    // with padded copies of b and x); the full one goes first so the two never coexist (the
    // memory estimate counts one workspace at the padded width, and the copies).
    if (lanes != laneWidth) workspace.reset();
    else if (!workspace) workspace = solver.makeWorkspace(laneWidth);  // freed for the last patch
    // With a patch, this solve only gives the patch's ring values and the final coarse solve's
    // starting point, so it stops kRingResidualScale earlier (docs/harmonic.md "Re-entrant edges").
    harmonic::SolveControl control;
    if (patch) control.toleranceScale = ReentrantPatch::kRingResidualScale;
    harmonic::SolveReport report = lanes == laneWidth ? solver.solve(b.data(), x.data(), *workspace, control)
                                                      : solver.solve(b.data(), x.data(), lanes, control);
    const double blockSeconds = secondsSince(t0);
    bake.stats.secondsSolve += blockSeconds;
    if (patch) {
      t0 = std::chrono::steady_clock::now();
      // The patch's solves have workspaces of their own: this one is idle until the next block,
      // so it is freed now and made again then (peak: one of them at a time, not both).
      workspace.reset();
      harmonic::SolveReport refined = patch->improve(first, lanes, x.data(), values.data());
      // The final solution's report, with the bake-grid iterations of both coarse solves.
      for (int l = 0; l < lanes; ++l) refined.lanes[std::size_t(l)].iterations += report.lanes[std::size_t(l)].iterations;
      refined.iterations += report.iterations;
      report = std::move(refined);
      bake.stats.secondsRefine += secondsSince(t0);
    }
    t0 = std::chrono::steady_clock::now();
    bake.valued.evaluate(system, vox.boundaryValues, first, lanes, x.data(), values.data());
    bake.stats.secondsBand += secondsSince(t0);
    for (int l = 0; l < lanes; ++l) {
      bake.vertexReports[std::size_t(first + l)] = report.lanes[std::size_t(l)];
      bake.stats.maxResidual = std::max(bake.stats.maxResidual, report.lanes[std::size_t(l)].residual);
    }
    bake.blocks.push_back({first, lanes, report.iterations, blockSeconds});
    bake.stats.maxIterations = std::max(bake.stats.maxIterations, report.iterations);
    // The check sums: the block's own (from 0, in lane order), then added to the bake's in block
    // order, so that partial bakes merged block by block give the same bits (harmonic_bake.h).
    std::vector<Vec3> laneVertex(static_cast<std::size_t>(lanes));
    for (int l = 0; l < lanes; ++l) laneVertex[std::size_t(l)] = cage.vertices[std::size_t(first + l)] - centre;
    const bool keepBlock = bool(options.blockSums);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, valuedCount, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        double u = 0.0, lx = 0.0, ly = 0.0, lz = 0.0;
        for (int l = 0; l < lanes; ++l) {
          const double w = values[i * std::size_t(lanes) + std::size_t(l)];
          const Vec3& v = laneVertex[std::size_t(l)];
          u += w;
          lx += w * v.x;
          ly += w * v.y;
          lz += w * v.z;
        }
        if (keepBlock) {
          blockUnity[i] = u;
          blockLinear[3 * i] = lx;
          blockLinear[3 * i + 1] = ly;
          blockLinear[3 * i + 2] = lz;
        }
        unity[i] += u;
        linear[3 * i] += lx;
        linear[3 * i + 1] += ly;
        linear[3 * i + 2] += lz;
      }
    });
    if (keepBlock) options.blockSums(bake.blocks.back(), blockUnity.data(), blockLinear.data(), bake);
    for (int l = 0; l < lanes; ++l) {
      if (first + l < firstVertex || first + l > lastVertex) continue;  // solved for its block only
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, valuedCount, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) column[i] = values[i * std::size_t(lanes) + std::size_t(l)];
      });
      sink(first + l, column.data(), bake);
    }
    const int done = std::min(first + lanes, lastVertex + 1) - firstVertex, total = lastVertex + 1 - firstVertex;
    if (options.progress) options.progress(done, total, report.iterations);
    checkInterrupted(options, int(100.0 * done / total));
  }

  double unityError = 0.0, linearError = 0.0;
  for (std::size_t i = 0; i < valuedCount; ++i) {
    if (bake.valued.kind[i] == harmonic::ValuedKind::Band) continue;
    foldSampleCheck(bake.domain, bake.valued.samples[i], centre, unity[i], &linear[3 * i], unityError, linearError);
  }
  bake.stats.maxUnityError = unityError;
  bake.stats.maxLinearError = linearError;
  return bake;
}

}  // namespace cagebake
