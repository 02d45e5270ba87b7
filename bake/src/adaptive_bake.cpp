// The adaptive bake pipeline (adaptive_bake.h).
#include "cagebake/bake/adaptive_bake.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "adaptive_checks.h"
#include "adaptive_layout.h"
#include "adaptive_patch.h"
#include "band_planner.h"
#include "cagebake/bake/cage_sdf.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/partial_bake.h"
#include "cagebake/bake/surface_cells.h"
#include "cagebake/grids/adaptive_bake_file_vdb.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/byte_size.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"
#include "composite_mgpcg.h"
#include "composite_prolongation.h"
#include "composite_system.h"
#include "sparse_handles.h"
#include "sparse_voxelizer.h"

namespace cagebake {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kProcessBytes = 48.0 * 1024 * 1024;  // as bake_pipeline.cpp
// The sparse voxeliser's surface blocks reach this far (samples) from the cage: >= the band
// planner's width (2) and the clipped cells' corners (1), sparse_voxelizer.h / band_planner.h.
constexpr int kSurfaceReach = 4;

// Where a stored value of a level comes from: a composite node (Free, Hanging, Dirichlet: the
// solve) or, for level 0's exterior samples, a valued sample of the band plan.
struct StoredSource {
  std::int32_t node = -1;    // composite node, -1 for a band-only sample
  std::int32_t valued = -1;  // valued index for Outside nodes and band samples, else -1
};

// Everything the block loop reads, built once.
struct AdaptivePlan {
  BakeDomain domain;
  SparseCageVoxelization vox;
  harmonic::LaplaceSystem uniform;  // empty: ValuedSamples::evaluate's argument (the compacted band reads none of it)
  harmonic::ValuedSamples valued;   // the uniform bake's valued samples and band recipes
  harmonic::AdaptiveLayout layout;
  harmonic::CompositeSystem system;
  harmonic::CompositeHierarchy hierarchy;
  std::vector<std::vector<StoredSource>> sources;  // [level][stored]
  std::vector<AdaptiveBakeLevel> levels;           // nodes and leaves; values filled by the blocks
  std::vector<std::int32_t> nodeOfValued;          // per valued Unknown/Dirichlet sample: its node, or -1
  std::unique_ptr<AdaptivePatch> patch;            // the 2x re-entrant patch (adaptive_patch.h), or null
  openvdb::FloatGrid::Ptr sdf;  // cage.sdf, made from the full band plan
  SignFixes signFixes;
  std::int64_t uniformUnknowns = 0;
  double voxelBytes = 0;  // the voxelisation's classes, cuts and crossings (freed before the solve)
  double fineCoverage = 1.0;  // share of the active fine cells in level-0 leaves
  int bandVoxels = 0;         // the layout's band, fine voxels (bandVoxels())
  double secondsLayout = 0, secondsComposite = 0, secondsHierarchy = 0, secondsPlanBand = 0, secondsSdf = 0;
};

// The share of the active fine cells that level-0 leaves cover (1: a uniform layout). The
// composite solve costs ~1.6x the uniform one per unknown and its assembly more, so a layout
// that saves little is slower than the uniform bake at the same resolution, and less accurate.
double fineCoverage(const harmonic::AdaptiveLayout& layout) {
  double all = 0.0;
  for (int l = 0; l < layout.levels(); ++l) all += double(layout.leaves[l].size()) * double(std::int64_t(1) << (3 * l));
  return all > 0.0 ? double(layout.leaves[0].size()) / all : 1.0;
}

// The re-entrant edges `edges` in fine index coordinates, graded demand boxes (adaptive_layout.h).
std::vector<harmonic::LevelDemand> reentrantDemand(const std::vector<Segment>& edges, const BakeDomain& d,
                                                   const AdaptiveBakeOptions& a) {
  if (!a.grading) return {};
  std::vector<std::array<std::array<double, 3>, 2>> segments;
  for (const Segment& s : edges) {
    const Vec3 p = d.toIndex(s.a), q = d.toIndex(s.b);
    segments.push_back({std::array<double, 3>{p.x, p.y, p.z}, std::array<double, 3>{q.x, q.y, q.z}});
  }
  if (segments.empty()) return {};
  return harmonic::gradedSegmentDemand(segments, a.gradeVoxels, a.gradeMu, a.levels);
}

std::int32_t valuedIndexOf(const harmonic::ValuedSamples& v, std::int64_t sample) {
  const auto it = std::lower_bound(v.samples.begin(), v.samples.end(), sample);
  return it != v.samples.end() && *it == sample ? std::int32_t(it - v.samples.begin()) : -1;
}

// Level l's stored nodes (composite `stored`), and at level 0 also the band samples, in flat order.
void buildStoredTables(AdaptivePlan& p, const std::string& cageName) {
  const int L = p.layout.levels();
  p.sources.assign(std::size_t(L), {});
  p.levels.assign(std::size_t(L), {});
  const auto& dom = p.domain;
  std::vector<std::int64_t> bandSamples;
  for (std::size_t i = 0; i < p.valued.size(); ++i)
    if (p.valued.kind[i] == harmonic::ValuedKind::Band) bandSamples.push_back(p.valued.samples[i]);
  std::size_t nextBand = 0;
  auto addBand = [&](std::int64_t s) {
    std::int32_t i, j, k;
    dom.coordinates(s, i, j, k);
    p.levels[0].nodes.push_back({i, j, k});
    p.sources[0].push_back({-1, valuedIndexOf(p.valued, s)});
  };
  for (const harmonic::StoredNode& sn : p.system.stored) {
    const std::size_t l = std::size_t(sn.level);
    StoredSource src{sn.node, -1};
    if (l == 0) {
      const std::int64_t s = dom.flatIndex(sn.i, sn.j, sn.k);
      while (nextBand < bandSamples.size() && bandSamples[nextBand] < s) addBand(bandSamples[nextBand++]);
      if (nextBand < bandSamples.size() && bandSamples[nextBand] == s) ++nextBand;
      if (p.system.kind[std::size_t(sn.node)] == harmonic::NodeKind::Outside) {
        src.valued = valuedIndexOf(p.valued, s);
        if (src.valued < 0)
          throw Error(ExitCode::Internal, cageName,
                      "internal error: a level-0 leaf corner outside the cage has no exterior band value (a bug: please "
                      "report it with the cage)");
      }
    }
    p.levels[l].nodes.push_back({sn.i, sn.j, sn.k});
    p.sources[l].push_back(src);
  }
  while (nextBand < bandSamples.size()) addBand(bandSamples[nextBand++]);
  for (int l = 0; l < L; ++l)
    for (std::uint64_t key : p.layout.leaves[std::size_t(l)].keys)
      p.levels[std::size_t(l)].leaves.push_back({harmonic::keyX(key), harmonic::keyY(key), harmonic::keyZ(key)});
}

// The composite node at each valued interior sample (the band recipes read only those near the
// cage, all level-0 nodes; a sample inside a coarse leaf has none and reads NaN, which the
// writer's finiteness check would catch).
void mapValuedToNodes(AdaptivePlan& p) {
  p.nodeOfValued.assign(p.valued.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.valued.size(), 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      if (p.valued.kind[v] == harmonic::ValuedKind::Band) continue;
      std::int32_t i, j, k;
      p.domain.coordinates(p.valued.samples[v], i, j, k);
      p.nodeOfValued[v] = p.system.nodes.find(i, j, k);
    }
  });
}

// MG levels past the layout's (merged coarser levels) until the box is ~8 coarse cells across:
// with only the layout's levels the coarsest matrix can be large (WireSphere at 256, 4 levels:
// 27000 rows, a 29 s sparse factorisation; the solver stops at <= 512 rows anyway).
int multigridLevels(const BakeDomain& d, int layoutLevels) {
  const std::int64_t extent = std::max({d.dims[0], d.dims[1], d.dims[2]}) - 1;
  int m = std::max(layoutLevels, 1);
  while (m < 16 && (extent >> (m - 1)) > 8) ++m;
  return m;
}

// The 2x re-entrant patch (adaptive_patch.h) around `edges`, while the classes are held. It only
// improves the accuracy, so a patch that cannot be built leaves the plain solution (as the
// uniform bake's).
void buildPatch(AdaptivePlan& p, const Cage& cage, const std::vector<Segment>& edges, const ReentrantPatchOptions& r,
                int mgLevels, HarmonicBakeStats& stats) {
  const auto t0 = Clock::now();
  try {
    p.patch = std::make_unique<AdaptivePatch>(cage, p.domain, edges, p.vox, p.layout, p.system, p.valued, mgLevels, r);
    stats.refinedUnknowns = p.patch->fineUnknowns();
    stats.refinedSamples = p.patch->innerCount();
    stats.refinementOverBudget = p.patch->overBudget();
    if (p.patch->empty()) p.patch.reset();
  } catch (const std::exception& e) {  // bad_alloc, or a patch that fails its checks
    p.patch.reset();
    stats.refinedUnknowns = stats.refinedSamples = 0;
    stats.refinementError = e.what();
  }
  stats.secondsRefine += secondsSince(t0);
}

// edgeGradeVoxels: every cage edge (the hat functions' kinks, convex and flat ones included), in
// fine index coordinates, as graded demand boxes (level l at >= c 4^l fine voxels from it).
std::vector<harmonic::LevelDemand> edgeDemand(const Cage& cage, const BakeDomain& d, const AdaptiveBakeOptions& a) {
  if (!(a.edgeGradeVoxels > 0.0)) return {};
  std::vector<std::array<std::array<double, 3>, 2>> segments;
  for (const auto& e : cage.edges) {
    const Vec3 p = d.toIndex(cage.vertices[e[0]]), q = d.toIndex(cage.vertices[e[1]]);
    segments.push_back({std::array<double, 3>{p.x, p.y, p.z}, std::array<double, 3>{q.x, q.y, q.z}});
  }
  if (segments.empty()) return {};
  return harmonic::gradedSegmentDemand(segments, a.edgeGradeVoxels, a.gradeMu, a.levels);
}

// The band in fine voxels: bandWidth, or more for a band of bandDiagonal world width.
int bandVoxels(const Cage& cage, const BakeDomain& d, const AdaptiveBakeOptions& a) {
  return std::max(a.bandWidth, int(std::ceil(a.bandDiagonal * cage.diagonal / d.voxelSize - 1e-9)));
}

// How far coordinate c of the axis falls from `target` (a fraction of a voxel above the sample
// row below it), in voxels, circularly, on a grid shifted by `shift` voxels.
double offTarget(double c, double origin, double h, double shift, double target) {
  const double g = (c - origin) / h - shift, f = g - std::floor(g) - target;
  return std::min(std::abs(f), 1.0 - std::abs(f));
}

// alignEdges: per axis, the shift in (-1/2, 1/2] voxel (in 1/32 steps; 0 wins ties) that brings
// the coordinates of the re-entrant edges perpendicular to that axis closest to `target` (the
// largest distance over them). The margin keeps >= margin - 1 samples around the box.
BakeDomain alignedDomain(BakeDomain d, const std::vector<Segment>& edges, double target) {
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> at;
    for (const Segment& s : edges) {
      const Vec3 e = s.b - s.a;
      if (std::abs(e[axis]) <= 1e-9 * norm(e)) at.push_back(s.a[axis]);
    }
    if (at.empty()) continue;
    auto worst = [&](double shift) {
      double w = 0.0;
      for (double c : at) w = std::max(w, offTarget(c, d.origin[axis], d.voxelSize, shift, target));
      return w;
    };
    double best = 0.0, bestWorst = worst(0.0);
    for (int k = -15; k <= 16; ++k) {
      const double shift = k / 32.0, w = worst(shift);
      if (w < bestWorst - 1e-9 || (w <= bestWorst + 1e-9 && std::abs(shift) < std::abs(best))) best = shift, bestWorst = w;
    }
    Vec3 o = d.origin;
    (axis == 0 ? o.x : axis == 1 ? o.y : o.z) += best * d.voxelSize;
    d.origin = o;
  }
  return d;
}

// The layout's options: --levels, --band, --level-width, the graded demand toward `edges` and,
// with the patch, its own level-0 demand where the grading does not already keep level 0.
harmonic::AdaptiveLayoutOptions layoutOptions(const Cage& cage, const std::vector<Segment>& edges, const BakeDomain& d,
                                              const AdaptiveBakeOptions& a, const ReentrantPatchOptions& r) {
  harmonic::AdaptiveLayoutOptions lo;
  lo.maxLevels = a.levels;
  lo.bandWidth = bandVoxels(cage, d, a);
  lo.levelWidth = a.levelWidth;
  lo.levelGrowth = a.levelGrowth;
  lo.thinCells = a.thinCells;
  lo.demand = reentrantDemand(edges, d, a);
  {
    const std::vector<harmonic::LevelDemand> e = edgeDemand(cage, d, a);
    lo.demand.insert(lo.demand.end(), e.begin(), e.end());
  }
  if (a.patch) {
    // The patch lives in level 0: keep its reach there when the grading does not already.
    const std::vector<harmonic::LevelDemand> patch =
        adaptivePatchDemand(edges, d, r, a.grading ? 4.0 * a.gradeVoxels : 0.0, a.levels);
    lo.demand.insert(lo.demand.end(), patch.begin(), patch.end());
  }
  return lo;
}

// The uniform bake's band plan on the composite system's Dirichlet samples, cage.sdf from it, and
// the compacted band (p.valued); the full plan is freed on return.
void planBand(AdaptivePlan& p, const Cage& cage) {
  auto t0 = Clock::now();
  const std::vector<std::int64_t> clipped = surfaceCellCornerSamples(cage, p.domain);
  const std::vector<harmonic::WallCut> walls = wallCuts(p.vox, cage);
  p.voxelBytes = double(p.vox.classes.bytes() + p.vox.cuts.size() * sizeof(harmonic::Cut));
  for (const auto& ax : p.vox.axes) p.voxelBytes += double(ax.crossings.size() * sizeof(AxisCrossing) + ax.lineStart.size() * 8);
  const harmonic::ValuedSamples near =
      harmonic::planValuedSamplesSparse(p.vox.classes, p.system.dirichlet, p.vox.cuts, 2, clipped, &walls);
  p.secondsPlanBand = secondsSince(t0);
  t0 = Clock::now();
  const auto& classes = p.vox.classes;
  const SampleIndex index = p.domain.index();
  const auto inside = [&](std::int64_t s) {
    const auto c = index.ijk(s);
    return classes.at(c[0], c[1], c[2]) != harmonic::SampleClass::Outside;
  };
  p.sdf = makeCageSignedDistanceBand(cage, p.domain, near, inside, p.signFixes);
  p.secondsSdf = secondsSince(t0);
  t0 = Clock::now();
  p.valued = harmonic::compactBand(near);
  p.secondsPlanBand += secondsSince(t0);
}

// The plan's counts in the uniform bake's statistics (harmonic_bake.h).
void fillPlanStats(const AdaptivePlan& p, HarmonicBakeStats& stats) {
  stats.samples = p.domain.sampleCount();
  stats.insideSamples = p.vox.insideSamples;
  stats.repairedSegments = 0;  // the sparse voxeliser has none (sparse_voxelizer.h)
  stats.crossings = p.vox.boundaryValues.rows();
  stats.unknowns = p.system.unknownCount;
  stats.dirichletSamples = std::int64_t(p.system.dirichlet.size());
  stats.cuts = p.system.cutCount;
  recordBandCounts(p.valued, stats);
}

// The estimate from the layout, before the composite system (the plan's largest part) exists: a
// lower bound of the estimate after the plan at one lane (lanesWithin), so that a bake it
// refuses would be refused anyway, only before ~600 bytes per unknown are allocated. Per leaf
// cell of any level: >= 0.75 unknowns (measured 0.834-0.863 on the qmvc cages at 128 and 256)
// of >= kLayoutPlanBytes each (the plan and one lane's solve: measured 830-840 per unknown at
// one lane). Measured: 0.67-0.77 of the one-lane estimate on the qmvc cages at 128 and 256
// (docs/harmonic.md "Adaptive bake: memory and scale"). The voxelisation (held meanwhile) is
// left out: the one-lane estimate has none, and it has its own check (refuseBeforeVoxelizing).
constexpr double kUnknownsPerLeaf = 0.75, kLayoutPlanBytes = 600.0;

std::int64_t layoutLeaves(const harmonic::AdaptiveLayout& layout) {
  std::int64_t n = 0;
  for (const auto& c : layout.leaves) n += std::int64_t(c.size());
  return n;
}

double layoutEstimate(const AdaptivePlan& p) {
  return kProcessBytes + kUnknownsPerLeaf * double(layoutLeaves(p.layout)) * kLayoutPlanBytes;
}

// Refuses (exit 69) a bake whose layout estimate is over `limit`, saying which resolution would
// fit: the unknowns grow about like the surface, N^2.
void refuseBeforeComposite(const AdaptivePlan& p, const std::string& cageName, int levels, double limit) {
  const double estimate = layoutEstimate(p);
  if (estimate <= limit) return;
  const int N = p.domain.resolution;
  const int fits = std::max(16, int(std::floor(N * std::sqrt(limit / estimate) / 16.0)) * 16);
  throw Error(ExitCode::Resources, cageName,
              fmt::format("an adaptive bake at resolution {} (about {:.1f} M unknowns over {} levels, from its layout) needs "
                          "at least {} even solving one cage vertex at a time, over the limit of {}; about resolution {} "
                          "would fit",
                          N, kUnknownsPerLeaf * double(layoutLeaves(p.layout)) / 1e6, levels, formatBytes(estimate),
                          formatBytes(limit), fits),
              "lower the resolution or raise the memory limit", {"resolution", "max-memory"});
}

// What the solve, the band, the store and the write do not read once the plan is made: the
// layout's leaves (in p.levels now), the node table's per-level corners and corner levels (the
// stored tables and the prolongations were built from them). ~25 bytes per node.
void freeAfterPlan(AdaptivePlan& p) {
  for (auto& c : p.layout.leaves) c = harmonic::SparseCells{};
  harmonic::OctreeNodes& o = p.system.nodes;
  std::vector<harmonic::SparseCells>().swap(o.corners);
  std::vector<std::vector<std::int32_t>>().swap(o.cornerNode);
  std::vector<std::uint16_t>().swap(o.cornerLevels);
}

// r: the re-entrant edges (r.minDihedralDegrees), which the grading and the patch both read, and
// the patch's radius, overlap and budget: the uniform bake's options (HarmonicFileOptions::reentrant).
// limit: the memory limit, checked from the layout before the composite system is built.
AdaptivePlan planAdaptive(const Cage& cage, const std::string& cageName, const HarmonicBakeOptions& bo,
                          const AdaptiveBakeOptions& a, const ReentrantPatchOptions& r, double limit,
                          HarmonicBakeStats& stats) {
  AdaptivePlan p;
  const std::vector<Segment> edges = reentrantEdges(cage, r.minDihedralDegrees);
  p.domain = makeBakeDomain(cage, bo.resolution, bo.margin);
  if (a.alignEdges >= 0.0) p.domain = alignedDomain(p.domain, edges, a.alignEdges);
  auto t0 = Clock::now();
  p.vox = voxelizeCageSparse(cage, p.domain, bo.tinyTheta, kSurfaceReach);
  // Interior control handles (docs/handles.md "Adaptive bakes"): Dirichlet samples as in the
  // uniform bake; the layout's rule (a) then keeps level 0 within the band around them.
  if (bo.handles)
    stats.handleSamples = addHandleSamplesSparse(cage, *bo.handles, p.vox, bo.handlesPath, stats.handleMinValue);
  stats.secondsVoxelize = secondsSince(t0);
  // The layout first (it reads only the classes and cuts): a layout that is (almost) all level 0
  // is baked uniformly instead (bakeAdaptiveFile), before any other part of the plan is paid for.
  t0 = Clock::now();
  p.bandVoxels = bandVoxels(cage, p.domain, a);
  p.layout = harmonic::buildAdaptiveLayout(p.vox.input(), layoutOptions(cage, edges, p.domain, a, r));
  p.secondsLayout = secondsSince(t0);
  p.fineCoverage = fineCoverage(p.layout);
  if (p.fineCoverage >= a.uniformCoverage) return p;
  refuseBeforeComposite(p, cageName, a.levels, limit);
  t0 = Clock::now();
  p.system = harmonic::buildCompositeSystem(p.vox.input(), p.layout);
  p.secondsComposite = secondsSince(t0);
  // The uniform bake's unknowns: its inside samples less the tiny-theta rule's (the same rule).
  p.uniformUnknowns = p.vox.insideSamples - std::int64_t(p.system.promotedSamples.size()) - stats.handleSamples;
  planBand(p, cage);
  t0 = Clock::now();
  // A_0 moves into the hierarchy (no copy: 12 bytes per non-zero), which the solver reads.
  p.hierarchy.prolongation =
      harmonic::buildCompositeProlongations(p.system, p.layout, multigridLevels(p.domain, a.levels)).prolongation;
  std::swap(p.hierarchy.matrix, p.system.matrix);  // the system's is now empty
  p.secondsHierarchy = secondsSince(t0);
  if (a.patch) buildPatch(p, cage, edges, r, multigridLevels(p.domain, a.levels), stats);
  // The classes and cuts are not needed any more (the band plan and the system hold theirs).
  std::vector<harmonic::Cut>().swap(p.vox.cuts);
  p.vox.classes = harmonic::BlockClasses{};
  p.vox.axes = {};
  buildStoredTables(p, cageName);
  std::vector<harmonic::StoredNode>().swap(p.system.stored);  // now in p.levels / p.sources
  mapValuedToNodes(p);
  fillPlanStats(p, stats);
  freeAfterPlan(p);
  return p;
}

// The memory model (estimated after the plan, before the solver and the block buffers exist).
// The plan's own arrays are held to the end; then three phases follow, each with its own peak,
// and the estimate is the largest (docs/harmonic.md "Adaptive bake: memory"):
//   solve: the solver (CompositeMgpcg::estimateBytes: its levels, setup or workspace), a block's
//          b and x, the check sums;
//   band:  the solver's levels, the block's x and node values, the band's x and out, then the
//          block's floats and grids of one level (built and spooled to disk at once);
//   write: the file assembled from the spool (copy buffers; the grids are on disk).
// The voxelisation is freed before the solve (and guarded by its own early check).
template <class... V>
double arrayBytes(const V&... v) {
  return (0.0 + ... + double(v.capacity() * sizeof(typename V::value_type)));
}
double cellsBytes(const harmonic::SparseCells& c) { return arrayBytes(c.keys, c.rowStart); }

// What the plan holds from the estimate to the end, measured by its arrays (capacities).
double planBytes(const AdaptivePlan& p) {
  double bytes = 0.0;
  for (const auto& c : p.layout.leaves) bytes += cellsBytes(c);
  const harmonic::CompositeSystem& s = p.system;
  const harmonic::OctreeNodes& o = s.nodes;
  bytes += cellsBytes(o.nodes) + arrayBytes(o.cornerLevels, o.hangingOf, o.hangingNode, o.hangingKind, o.constraintStart,
                                            o.constraintNode, o.constraintWeight);
  for (std::size_t l = 0; l < o.corners.size(); ++l) bytes += cellsBytes(o.corners[l]) + arrayBytes(o.cornerNode[l]);
  bytes += arrayBytes(s.kind, s.valueRow, s.unknownOfNode, s.nodeOfUnknown, s.termStart, s.termRow, s.termWeight, s.dirichlet,
                      s.promotedSamples);
  const harmonic::BoundaryValues& g = p.vox.boundaryValues;
  bytes += arrayBytes(g.rowStart, g.column, g.value);
  bytes += double(p.valued.bytes()) + arrayBytes(p.nodeOfValued);
  const harmonic::CsrMatrix& A = p.hierarchy.matrix;  // A_0, moved from the system
  bytes += arrayBytes(A.rowStart, A.column, A.value);
  for (const auto& P : p.hierarchy.prolongation) bytes += arrayBytes(P.rowStart, P.column, P.value);
  for (std::size_t l = 0; l < p.levels.size(); ++l) bytes += arrayBytes(p.sources[l], p.levels[l].nodes, p.levels[l].leaves);
  if (p.patch) bytes += p.patch->heldBytes();
  return bytes + double(p.sdf ? p.sdf->memUsage() : 0);
}

// The output grids (all of them; the writer holds one block's of one level): per weight grid and level, OpenVDB
// leaves (8^3 floats and masks, ~2.2 KB) over the 8^3 blocks holding stored nodes (counted), and
// the internal nodes any grid allocates (estimateBakeGridBytes' figures) (cage.sdf is in planBytes).
double adaptiveGridBytes(const AdaptivePlan& p, const Cage& cage) {
  double leaves = 0.0, levelNodes = 0.0;
  for (std::size_t l = 0; l < p.levels.size(); ++l) {
    std::vector<std::uint64_t> blocks;
    blocks.reserve(p.levels[l].nodes.size() / 64 + 1);
    for (const auto& n : p.levels[l].nodes)
      blocks.push_back(harmonic::packKey(n[0] >> 3, n[1] >> 3, n[2] >> 3));
    std::sort(blocks.begin(), blocks.end());
    leaves += double(std::unique(blocks.begin(), blocks.end()) - blocks.begin());
    double spans128 = 1.0;
    for (int k = 0; k < 3; ++k) spans128 *= std::ceil(double(p.domain.dims[std::size_t(k)] >> l) / 128.0);
    levelNodes += spans128 * 33800.0 + 274500.0 + 4096.0;
  }
  return 1.05 * (leaves * 2200.0 + levelNodes) * double(cage.vertexCount());  // cage.sdf: in planBytes
}


struct PhaseBytes {
  double solve = 0, band = 0, write = 0;
  double peak() const { return std::max({solve, band, write}); }
};

// What each phase adds to the plan at a block width of `lanes`. The weight grids are built and
// spooled block by block (storeBlock, AdaptiveBakeWriter): what the bake holds of them is the
// check sums and the writer's flags (32 + 1 bytes per stored node), and while a block stores,
// one level's floats and grids of its `lanes` vertices (`grids` / V per vertex at most).
PhaseBytes phaseBytes(const AdaptivePlan& p, int lanes, std::size_t vertices, double grids) {
  std::size_t stored = 0, widest = 0;
  for (const auto& l : p.levels) stored += l.nodes.size(), widest = std::max(widest, l.nodes.size());
  const double L = double(lanes), n = double(p.system.unknownCount);
  const double out = double(stored) * 33;  // check sums, the writer's kept flags
  const double store = L * (double(widest) * 4 + grids / double(std::max<std::size_t>(vertices, 1)));
  const auto shapes = harmonic::CompositeMgpcg::estimateBytes(p.hierarchy, lanes);
  PhaseBytes b;
  b.solve = double(shapes) + n * L * 16 + out;  // b, x
  b.band = double(harmonic::CompositeMgpcg::estimateBytes(p.hierarchy, 0)) + n * L * 8 +
           double(p.system.nodes.size()) * L * 8 + double(p.valued.size()) * (L * 16) + out + store;
  // The patch's two solvers and vectors live through the solve and the refinement after the band.
  const double patch = p.patch ? double(p.patch->solveBytes(lanes)) : 0.0;
  b.solve += patch;
  b.band += patch;
  b.write = out + 4.0 * 1024 * 1024;  // the spool's and the file's copy buffers
  return b;
}

int lanesWithin(const AdaptivePlan& p, const Cage& cage, int requested, double fixed, double grids, double limit,
                double& estimate) {
  for (int lanes : {16, 8, 4, 1}) {
    if (lanes > requested && lanes != 1) continue;
    estimate = fixed + phaseBytes(p, lanes, cage.vertexCount(), grids).peak();
    if (estimate <= limit) return lanes;
  }
  return 0;
}

// Running sums for the a-posteriori checks (about the bounding-box centre, as v1): each block's
// sums over its lanes are added in block order, as the uniform bake folds them, so that a merge
// of partial bakes folds the parts' block sums to the same bits (docs/farm.md "Adaptive parts").
struct CheckSums {
  std::vector<std::vector<double>> unity, linear;  // [level][stored], [level][3 stored]; empty in a part
};

// A partial bake's check sums (partial_bake.h): per solved block, the sums at every interior
// stored node, listed as adaptiveNodeKey in level then stored order.
struct PartChecks {
  PartialCheckSums sums;
  std::vector<std::vector<std::int64_t>> index;  // [level][stored]: position in sums.samples, -1 for a band sample
};

PartChecks makePartChecks(const AdaptivePlan& p) {
  PartChecks c;
  c.index.resize(p.levels.size());
  for (std::size_t l = 0; l < p.levels.size(); ++l) {
    c.index[l].assign(p.levels[l].nodes.size(), -1);
    for (std::size_t s = 0; s < p.levels[l].nodes.size(); ++s) {
      if (p.sources[l][s].valued >= 0) continue;
      c.index[l][s] = std::int64_t(c.sums.samples.size());
      c.sums.samples.push_back(detail::adaptiveNodeKey(int(l), p.levels[l].nodes[s]));
    }
  }
  return c;
}

// One block's values, level by level, as floats into the writer (which builds and spools their
// grids at once, so only one block's values and grids are ever held; a part keeps only its
// range's vertices), and its sums into the check sums (and the part's block sums).
void storeBlock(AdaptivePlan& p, const Cage& cage, VertexRange range, int first, int lanes, const double* nodeValues,
                const double* band, CheckSums& sums, PartChecks* part, AdaptiveBakeWriter& writer) {
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  PartialCheckSums::Block* block = nullptr;
  if (part) {
    part->sums.blocks.emplace_back();
    block = &part->sums.blocks.back();
    block->firstVertex = first;
    block->lanes = lanes;
    block->unity.assign(part->sums.samples.size(), 0.0);
    block->linear.assign(3 * part->sums.samples.size(), 0.0);
  }
  const bool running = !sums.unity.empty();
  const int lo = std::max(first, range.first), hi = std::min(first + lanes - 1, range.last);
  std::vector<float> values;
  for (std::size_t l = 0; l < p.levels.size(); ++l) {
    const AdaptiveBakeLevel& level = p.levels[l];
    const std::size_t n = level.nodes.size();
    values.assign(std::size_t(hi - lo + 1) * n, 0.0f);
    const auto& src = p.sources[l];
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t s = r.begin(); s != r.end(); ++s) {
        const bool fromBand = src[s].valued >= 0;
        const double* w = fromBand ? band + std::size_t(src[s].valued) * std::size_t(lanes)
                                   : nodeValues + std::size_t(src[s].node) * std::size_t(lanes);
        double unity = 0.0, lx = 0.0, ly = 0.0, lz = 0.0;
        for (int c = 0; c < lanes; ++c) {
          const int v = first + c;
          if (v >= lo && v <= hi) values[std::size_t(v - lo) * n + s] = float(w[c]);
          if (fromBand) continue;
          const Vec3 d = cage.vertices[std::size_t(v)] - centre;
          unity += w[c];
          lx += w[c] * d.x;
          ly += w[c] * d.y;
          lz += w[c] * d.z;
        }
        if (fromBand) continue;
        if (running) {
          sums.unity[l][s] += unity;
          sums.linear[l][3 * s] += lx;
          sums.linear[l][3 * s + 1] += ly;
          sums.linear[l][3 * s + 2] += lz;
        }
        if (block) {
          const std::size_t i = std::size_t(part->index[l][s]);
          block->unity[i] = unity;
          block->linear[3 * i] = lx;
          block->linear[3 * i + 1] = ly;
          block->linear[3 * i + 2] = lz;
        }
      }
    });
    writer.addWeights(int(l), std::size_t(lo), std::size_t(hi - lo + 1), values.data());
  }
}

void finishChecks(const AdaptivePlan& p, const Cage& cage, const CheckSums& sums, HarmonicBakeStats& stats) {
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  double unity = 0.0, linear = 0.0;
  for (std::size_t l = 0; l < p.levels.size(); ++l)
    for (std::size_t s = 0; s < p.levels[l].nodes.size(); ++s) {
      if (p.sources[l][s].valued >= 0) continue;
      detail::foldAdaptiveNodeCheck(p.domain.origin, p.domain.voxelSize, int(l), p.levels[l].nodes[s], centre,
                                    sums.unity[l][s], &sums.linear[l][3 * s], unity, linear);
    }
  stats.maxUnityError = unity;
  stats.maxLinearError = linear;
}

// The band's values for a block: valued samples inside the cage read the composite node values
// (band recipes only read those near the cage), then the uniform bake's recipes.
void evaluateBand(const AdaptivePlan& p, const double* nodeValues, int first, int lanes, std::vector<double>& bandX,
                  std::vector<double>& band) {
  const std::size_t n = p.valued.size(), L = std::size_t(lanes);
  bandX.assign(n * L, std::numeric_limits<double>::quiet_NaN());
  band.assign(n * L, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const std::int32_t node = p.nodeOfValued[v];
      if (node >= 0 && p.valued.kind[v] == harmonic::ValuedKind::Unknown)
        std::copy(nodeValues + std::size_t(node) * L, nodeValues + std::size_t(node + 1) * L, bandX.data() + v * L);
    }
  });
  p.valued.evaluate(p.uniform, p.vox.boundaryValues, first, lanes, bandX.data(), band.data());
}

struct SolveResult {
  std::vector<harmonic::LaneReport> reports;
  std::vector<BakeBlock> blocks;
  int maxIterations = 0;
  double maxResidual = 0.0, secondsSetup = 0.0;
  double secondsStore = 0.0;  // the blocks' grids, built and spooled (AdaptiveBakeWriter::addWeights)
  int mgLevels = 0;
};

// One block of lanes [first, first + lanes): the composite solve, its node and band values, with
// the patch the Schwarz iteration and the values again, then the level tables and check sums.
// Each buffer lives only as long as it is read, so that the solve's peak (b, x and the solver's
// workspace) and the band's (node values and the band) do not add up. Returns the block's
// report (with the patch: its second solve's, iterations summed with the first's) and adds the
// phases' seconds to stats; *blockSeconds: the solve's and the refinement's; *storeSeconds: += its grids' (storeBlock).
harmonic::SolveReport solveBlock(AdaptivePlan& p, const Cage& cage, const harmonic::CompositeMgpcg& solver, VertexRange range,
                                 int first, int lanes, CheckSums& sums, PartChecks* part, AdaptiveBakeWriter& writer,
                                 HarmonicBakeStats& stats, double* blockSeconds, double* storeSeconds) {
  auto t0 = Clock::now();
  std::vector<double> b(std::size_t(p.system.unknownCount) * std::size_t(lanes)), x(b.size());
  p.system.assembleRhs(p.vox.boundaryValues, first, lanes, b.data());
  // With a patch this solve only gives the ring values and the second solve's start, so it
  // stops kRingResidualScale earlier (as the uniform bake's, docs/harmonic.md "Re-entrant edges").
  harmonic::SolveControl control;
  if (p.patch) control.toleranceScale = ReentrantPatch::kRingResidualScale;
  harmonic::SolveReport report = solver.solve(b.data(), x.data(), lanes, control);
  std::vector<double>().swap(b);
  *blockSeconds = secondsSince(t0);
  stats.secondsSolve += *blockSeconds;
  t0 = Clock::now();
  std::vector<double> nodeValues(std::size_t(p.system.nodes.size()) * std::size_t(lanes)), bandX, band;
  p.system.expand(x.data(), lanes, p.vox.boundaryValues, first, nodeValues.data());
  if (!p.patch) std::vector<double>().swap(x);  // the patch improves x in place below
  evaluateBand(p, nodeValues.data(), first, lanes, bandX, band);
  if (p.patch) {
    stats.secondsBand += secondsSince(t0);
    t0 = Clock::now();
    harmonic::SolveReport refined = p.patch->improve(first, lanes, x.data(), nodeValues.data(), band.data());
    for (int l = 0; l < lanes; ++l) refined.lanes[std::size_t(l)].iterations += report.lanes[std::size_t(l)].iterations;
    refined.iterations += report.iterations;
    report = std::move(refined);
    const double refine = secondsSince(t0);
    stats.secondsRefine += refine;
    *blockSeconds += refine;
    t0 = Clock::now();
    p.system.expand(x.data(), lanes, p.vox.boundaryValues, first, nodeValues.data());
    evaluateBand(p, nodeValues.data(), first, lanes, bandX, band);
  }
  std::vector<double>().swap(bandX);
  stats.secondsBand += secondsSince(t0);
  t0 = Clock::now();
  storeBlock(p, cage, range, first, lanes, nodeValues.data(), band.data(), sums, part, writer);
  *storeSeconds += secondsSince(t0);
  return report;
}

// The blocks of laneWidth vertices from vertex 0 that hold a vertex of `range` (all of them for
// a whole bake): a part solves the whole bake's blocks, so its lanes are the whole bake's.
SolveResult solveBlocks(AdaptivePlan& p, const Cage& cage, const HarmonicBakeOptions& bo, int laneWidth, VertexRange range,
                        PartChecks* part, AdaptiveBakeWriter& writer, HarmonicBakeStats& stats) {
  SolveResult out;
  harmonic::CompositeMgpcgOptions mo;
  mo.tolerance = bo.tolerance * bo.residualFactor;
  mo.maxIterations = bo.maxIterations;
  auto t0 = Clock::now();
  const harmonic::CompositeMgpcg solver(p.hierarchy, mo);
  out.secondsSetup = secondsSince(t0);
  out.mgLevels = solver.levelCount();
  if (p.patch) {
    harmonic::MgpcgOptions fo;  // the uniform bake's patch solver (harmonic_bake.cpp)
    fo.tolerance = mo.tolerance;
    fo.maxIterations = mo.maxIterations;
    p.patch->prepare(fo, mo);
    out.secondsSetup = secondsSince(t0);
  }
  const int vertices = int(cage.vertexCount());
  CheckSums sums;
  for (const auto& l : p.levels) {
    if (part) break;  // only the merge knows the whole bake's sums
    sums.unity.emplace_back(l.nodes.size(), 0.0);
    sums.linear.emplace_back(3 * l.nodes.size(), 0.0);
  }
  out.reports.resize(std::size_t(vertices));
  for (int first = 0; first < vertices; first += laneWidth) {
    const int lanes = std::min(laneWidth, vertices - first);
    if (first + lanes - 1 < range.first || first > range.last) continue;
    double blockSeconds = 0.0;
    const harmonic::SolveReport report = solveBlock(p, cage, solver, range, first, lanes, sums, part, writer, stats, &blockSeconds, &out.secondsStore);
    for (int l = 0; l < lanes; ++l) {
      out.reports[std::size_t(first + l)] = report.lanes[std::size_t(l)];
      out.maxResidual = std::max(out.maxResidual, report.lanes[std::size_t(l)].residual);
    }
    out.blocks.push_back({first, lanes, report.iterations, blockSeconds});
    out.maxIterations = std::max(out.maxIterations, report.iterations);
    if (bo.progress) bo.progress(first + lanes, vertices, report.iterations);
    if (bo.interrupter && bo.interrupter->wasInterrupted(int(100.0 * (first + lanes) / vertices)))
      throw Cancelled("bake cancelled");
  }
  if (!part) finishChecks(p, cage, sums, stats);
  return out;
}

// The "adaptive" object of the solver JSON.
nlohmann::ordered_json adaptiveJson(const AdaptivePlan& p, const AdaptiveBakeOptions& a, const SolveResult& s) {
  nlohmann::ordered_json j;
  j["levels"] = a.levels;
  j["band"] = a.bandWidth;
  j["level_width"] = a.levelWidth;
  // The interface options only when used, so that a bake without them keeps its bytes.
  if (a.bandDiagonal > 0.0) j["band_diagonal"] = a.bandDiagonal, j["band_voxels"] = p.bandVoxels;
  if (a.levelGrowth > 0.0) j["level_growth"] = a.levelGrowth;
  if (a.edgeGradeVoxels > 0.0) j["edge_grade_voxels"] = a.edgeGradeVoxels;
  if (a.thinCells > 0) j["thin_cells"] = a.thinCells;
  if (a.alignEdges >= 0.0)
    j["align_edges"] = a.alignEdges, j["origin"] = {p.domain.origin.x, p.domain.origin.y, p.domain.origin.z};
  j["grading"] = a.grading;
  j["grade_voxels"] = a.gradeVoxels;
  if (p.patch)
    j["patch"] = {{"fine_unknowns", p.patch->fineUnknowns()}, {"inner_nodes", p.patch->innerCount()},
                  {"ring_samples", p.patch->ringCount()}, {"outer_unknowns", p.patch->outerUnknowns()}};
  j["uniform_unknowns"] = p.uniformUnknowns;
  j["composite_unknowns"] = p.system.unknownCount;
  j["hanging_nodes"] = {{"edge", p.system.edgeHangingNodes()}, {"face", p.system.faceHangingNodes()}};
  nlohmann::ordered_json leaves = nlohmann::ordered_json::array(), stored = nlohmann::ordered_json::array(),
                         mg = nlohmann::ordered_json::array();
  for (std::size_t l = 0; l < p.levels.size(); ++l) {
    leaves.push_back(p.levels[l].leaves.size());
    stored.push_back(p.levels[l].nodes.size());
  }
  mg.push_back(p.hierarchy.matrix.rows);
  for (const auto& P : p.hierarchy.prolongation) mg.push_back(P.cols);
  j["leaves_per_level"] = std::move(leaves);
  j["stored_per_level"] = std::move(stored);
  j["mg_unknowns"] = std::move(mg);
  j["mg_levels_used"] = s.mgLevels;
  return j;  // no seconds: the file must be the same bytes on every run (phaseSeconds has them)
}

// The whole bake a version-2 part belongs to (cagebake.part_bake, partial_bake.h): version 1's
// identity with format_version 2 and every adaptive option that changes the file.
// `cage`: the control cage with handles, whose fingerprint and V + H vertices are the identity's,
// and `handles` its handles (null without: no "handles" key, so such a part keeps its bytes).
std::string adaptivePartIdentity(const Cage& cage, const HarmonicFileOptions& o, const AdaptiveBakeOptions& a,
                                 const std::string& edgeRefinement, int lanes, const ControlHandles* handles) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(
      partBakeIdentity(o.toolVersion, cageFingerprint(cage), int(cage.vertexCount()), o.resolution, o.tolerance,
                       o.maxIterations, o.prune, edgeRefinement, lanes, o.allowInexact,
                       handles ? controlHandlesIdentity(*handles) : std::string()));
  j["format_version"] = kBakeFormatVersionAdaptive;
  const ReentrantPatchOptions& r = o.reentrant;  // the grading's and the patch's (one set for both bakes)
  j["adaptive"] = {{"levels", a.levels},           {"band", a.bandWidth},
                   {"level_width", a.levelWidth},  {"grading", a.grading},
                   {"grade_voxels", a.gradeVoxels}, {"grade_mu", a.gradeMu},
                   {"reentrant_degrees", r.minDihedralDegrees}, {"patch", a.patch},
                   {"patch_radius", r.radius},     {"patch_budget", r.maxFineUnknownsRatio}};
  // The layout options near the cage change the plan too, so parts baked with other values must
  // not merge; each only when used, as in adaptiveJson, so that other parts keep their bytes.
  nlohmann::ordered_json& layout = j["adaptive"];
  if (a.bandDiagonal > 0.0) layout["band_diagonal"] = a.bandDiagonal;
  if (a.levelGrowth > 0.0) layout["level_growth"] = a.levelGrowth;
  if (a.edgeGradeVoxels > 0.0) layout["edge_grade_voxels"] = a.edgeGradeVoxels;
  if (a.thinCells > 0) layout["thin_cells"] = a.thinCells;
  if (a.alignEdges >= 0.0) layout["align_edges"] = a.alignEdges;
  return j.dump();
}

HarmonicFileResult finishAdaptiveFile(const Cage& cage, const std::string& cageName, const std::string& output,
                                      const HarmonicFileOptions& o, const HarmonicBakeOptions& bo,
                                      const AdaptiveBakeOptions& a, AdaptivePlan& p, const SolveResult& solved,
                                      VertexRange range, const PartChecks* part, AdaptiveBakeWriter& writer,
                                      HarmonicFileResult& result) {
  BakeWriteResult& w = result.write;
  // The uniform writer's checks and metadata (bake_writer.h), with its default residual factor
  // and tinyTheta.
  BakeWriteOptions wo;
  wo.bake.tolerance = o.tolerance;
  wo.pruneTolerance = o.prune;
  wo.allowInexact = o.allowInexact;
  wo.toolVersion = o.toolVersion;
  if (part) {  // a part checks its own vertices; the accuracy check is the merge's
    wo.partial = true;
    wo.bake.firstVertex = range.first;
    wo.bake.lastVertex = range.last;
    wo.partBake = adaptivePartIdentity(cage, o, a, result.edgeRefinement, result.blockLanes, bo.handles);
  }
  wo.bake.handles = bo.handles;  // the cagebake.handles metadata (fillBakeMetadata)
  checkBakeSolution(cage, cageName, wo, w);
  if (!w.inexactMessage.empty()) result.warnings.push_back(w.inexactMessage + " (--allow-inexact: written anyway)");
  BakeMetadata& meta = w.metadata;
  meta.layout = p.domain;  // its BakeGridLayout part (bake_domain.h)
  w.signFixes = p.signFixes;
  w.secondsSdf = p.secondsSdf;
  fillBakeMetadata(cage, wo, w);
  if (part) fillPartialMetadata(meta, w.bake, p.signFixes, range, wo.partBake, part->sums);
  nlohmann::ordered_json stats = nlohmann::ordered_json::parse(meta.statsJson);
  stats["adaptive"] = adaptiveJson(p, a, solved);
  meta.statsJson = stats.dump();
  const auto t0 = Clock::now();
  BakeTrailerWriter trailer;
  if (part) {  // its part table: every grid's CRC-32, so that merge copies the bytes (docs/farm.md)
    meta.partTableVersion = kBakePartTableVersion;
    trailer = [&meta](std::ostream& os, const std::string& written) { writeAdaptivePartTable(os, written, meta); };
  }
  writer.write(meta, p.sdf, trailer);  // the spooled grids (written block by block, solveBlocks)
  w.secondsWrite = secondsSince(t0) + solved.secondsStore;
  return result;
}

// Refusals before the sparse voxelisation: a voxel below OpenVDB's smallest (DataError), and
// the voxelisation's own estimate over `limit` (Resources).
void refuseBeforeVoxelizing(const Cage& cage, const std::string& cageName, const BakeDomain& domain, double limit) {
  if (!(domain.voxelSize >= kMinBakeVoxelSize))
    throw Error(ExitCode::DataError, cageName,
                fmt::format("the voxel size {:.3g} at resolution {} is below OpenVDB's smallest, {:.3g} world units (the "
                            "cage is too small)",
                            domain.voxelSize, domain.resolution, kMinBakeVoxelSize),
                "scale the cage up (and the model with it) or lower the resolution", {"resolution"});
  const double early = double(estimateSparseVoxelizationBytes(cage, domain, kSurfaceReach)) + kProcessBytes;
  if (early > limit)
    throw Error(ExitCode::Resources, cageName,
                "an adaptive bake at resolution " + std::to_string(domain.resolution) + " needs about " +
                    formatBytes(early) + " for its voxelisation alone, over the limit of " + formatBytes(limit),
                "lower the resolution or raise the memory limit", {"resolution", "max-memory"});
}

// Thin cages (the Ogre up to 128 is all level 0): the uniform bake, version 1, after the plan
// `p` (its voxelisation) is freed, saying so through o.note.
HarmonicFileResult bakeUniformInstead(const Cage& cage, const std::string& cageName, const std::string& output,
                                      const HarmonicFileOptions& o, const AdaptiveBakeOptions& a, AdaptivePlan& p) {
  const double coverage = p.fineCoverage;
  {  // free the voxelisation before the uniform bake makes its own
    AdaptivePlan freed;
    std::swap(p, freed);
  }
  if (o.note)
    o.note(fmt::format("adaptive layout at resolution {}: level 0 covers {:.0f}% of the cells (>= {:.0f}%): baked "
                       "uniformly (version 1)",
                       o.resolution, 100.0 * coverage, 100.0 * a.uniformCoverage));
  return bakeHarmonicFile(cage, cageName, output, o);
}

// The solve's reports, counts and phase seconds in the result (the plan's seconds and the
// solver's setup are the uniform bake's "system" seconds).
void recordSolve(const AdaptivePlan& p, const SolveResult& solved, HarmonicFileResult& result) {
  HarmonicBake& bake = result.write.bake;
  bake.stats.secondsSystem = p.secondsPlanBand + p.secondsLayout + p.secondsComposite + p.secondsHierarchy;
  bake.stats.secondsSystem += solved.secondsSetup;
  bake.vertexReports = solved.reports;
  bake.blocks = solved.blocks;
  bake.stats.maxIterations = solved.maxIterations;
  bake.stats.maxResidual = solved.maxResidual;
  bake.stats.levels = solved.mgLevels;
  result.phaseSeconds = {{"band_plan", p.secondsPlanBand},   {"layout", p.secondsLayout},
                         {"composite", p.secondsComposite}, {"hierarchy", p.secondsHierarchy},
                         {"solver_setup", solved.secondsSetup}};
}

}  // namespace

void checkAdaptiveBakeOptions(const AdaptiveBakeOptions& a) {
  if (a.levels < 2 || a.levels > 16)
    throw Error(ExitCode::Usage, "--levels", "must be in [1, 16] (1: the uniform bake), got " + std::to_string(a.levels));
  if (a.bandWidth < 2 || a.bandWidth > 64)
    throw Error(ExitCode::Usage, "--band", "must be in [2, 64] fine voxels, got " + std::to_string(a.bandWidth));
  if (!(a.uniformCoverage >= 0.0))
    throw Error(ExitCode::Usage, "--uniform-coverage", "must be >= 0 (above 1: never bake uniformly)");
  if (a.levelWidth < 0 || a.levelWidth > 64)
    throw Error(ExitCode::Usage, "--level-width", "must be in [0, 64] cells, got " + std::to_string(a.levelWidth));
  if (!(a.bandDiagonal >= 0.0 && a.bandDiagonal <= 0.5))
    throw Error(ExitCode::Usage, "--band-diagonal",
                fmt::format("must be in [0, 0.5] (a fraction of the diagonal), got {}", a.bandDiagonal));
  if (!(a.edgeGradeVoxels >= 0.0 && a.edgeGradeVoxels <= 1024.0))
    throw Error(ExitCode::Usage, "--edge-grade", fmt::format("must be in [0, 1024] fine voxels, got {}", a.edgeGradeVoxels));
  if (!(a.levelGrowth >= 0.0 && a.levelGrowth <= 64.0))
    throw Error(ExitCode::Usage, "--level-growth", fmt::format("must be in [0, 64], got {}", a.levelGrowth));
  if (a.thinCells < 0 || a.thinCells > 64)
    throw Error(ExitCode::Usage, "--thin-cells", "must be in [0, 64] cells, got " + std::to_string(a.thinCells));
  if (std::isnan(a.alignEdges) || a.alignEdges >= 1.0)
    throw Error(ExitCode::Usage, "--align-edges", fmt::format("must be in [0, 1) (a fraction of a voxel), got {}", a.alignEdges));
  if (!(a.gradeVoxels > 0.0 && a.gradeVoxels <= 1024.0))
    throw Error(ExitCode::Usage, "--grade", "must be in (0, 1024] fine voxels, got " + std::to_string(a.gradeVoxels));
}

namespace {

// The plan, block width and memory estimate of an adaptive bake, before any solve; `uniform`:
// the layout is (almost) all level 0, so the bake is the uniform one (the plan is then kept for
// bakeUniformInstead, which frees it).
struct PreparedAdaptive {
  AdaptivePlan plan;
  bool uniform = false;
  int lanes = 0;
  double estimate = 0.0, gridBytes = 0.0;
  std::string edgeRefinement;
};

PreparedAdaptive prepareAdaptive(const Cage& cage, const std::string& cageName, const HarmonicFileOptions& o,
                                 const AdaptiveBakeOptions& a, const HarmonicBakeOptions& bo, HarmonicBakeStats& stats) {
  PreparedAdaptive r;
  const BakeDomain domain = makeBakeDomain(cage, bo.resolution, bo.margin);
  const double limit = double(o.maxMemoryBytes ? o.maxMemoryBytes : defaultMemoryLimit());
  refuseBeforeVoxelizing(cage, cageName, domain, limit);
  r.plan = planAdaptive(cage, cageName, bo, a, o.reentrant, limit, stats);
  AdaptivePlan& p = r.plan;
  if (p.fineCoverage >= a.uniformCoverage) {
    r.uniform = true;
    return r;
  }
  if (p.system.unknownCount == 0 && p.system.dirichlet.empty())
    throw Error(ExitCode::DataError, cageName,
                fmt::format("no grid sample lies inside the cage at resolution {} (it is thinner than a voxel, {:.3g} "
                            "world units, everywhere)",
                            domain.resolution, domain.voxelSize),
                "raise the resolution", {"resolution"});
  const double fixed = planBytes(p) + kProcessBytes;
  r.gridBytes = adaptiveGridBytes(p, cage);
  r.lanes = lanesWithin(p, cage, harmonicBlockWidth(cage, bo), fixed, r.gridBytes, limit, r.estimate);
  if (r.lanes == 0)
    throw Error(ExitCode::Resources, cageName,
                "an adaptive bake at resolution " + std::to_string(o.resolution) + " (" +
                    std::to_string(p.system.unknownCount) + " unknowns over " + std::to_string(a.levels) +
                    " levels) needs about " + formatBytes(r.estimate) + " even solving one cage vertex at a time, over the limit of " +
                    formatBytes(limit),
                "lower the resolution or raise the memory limit", {"resolution", "max-memory"});
  r.edgeRefinement = p.patch ? (a.grading ? "graded, 2x patch" : "2x patch") : (a.grading ? "graded" : "off");
  return r;
}

// An adaptive bake's (or plan's) cage and options: with interior control handles
// (docs/handles.md), the control cage's V + H vertices, the solver told the handles, and the 2x
// patch off, as in the uniform bake (its finer grid knows no handles). Throws what
// loadControlCage throws.
struct AdaptiveControls {
  std::unique_ptr<ControlCage> controls;  // null without handles
  AdaptiveBakeOptions a;
  HarmonicBakeOptions bo;  // the uniform bake's solver options (its patch options are not read)
  const Cage* cage = nullptr;
  // The edge refinement word with handles when the patch was asked for (else `word`).
  std::string edgeRefinement(const AdaptiveBakeOptions& asked, const std::string& word) const {
    if (!controls || !asked.patch) return word;
    return a.grading ? "graded, no 2x patch (control handles)" : "off (control handles)";
  }
};

AdaptiveControls adaptiveControls(const Cage& cageIn, const HarmonicFileOptions& o, const AdaptiveBakeOptions& aIn) {
  AdaptiveControls c;
  c.a = aIn;
  c.bo = harmonicBakeOptionsOf(o);
  c.cage = &cageIn;
  if (o.controls.empty()) return c;
  c.controls = std::make_unique<ControlCage>(loadControlCage(cageIn, o.controls, o.resolution));
  c.a.patch = false;
  c.bo.handles = &c.controls->handles;
  c.bo.handlesPath = o.controls;
  c.cage = &c.controls->control;
  return c;
}

}  // namespace

HarmonicFilePlan planAdaptiveFile(const Cage& cageIn, const std::string& cageName, const HarmonicFileOptions& o,
                                  const AdaptiveBakeOptions& aIn) {
  checkAdaptiveBakeOptions(aIn);
  initializeOpenVdb();
  const AdaptiveControls c = adaptiveControls(cageIn, o, aIn);  // as bakeAdaptiveFile's: V + H with handles
  const Cage& cage = *c.cage;
  HarmonicBakeStats stats;
  const PreparedAdaptive r = prepareAdaptive(cage, cageName, o, c.a, c.bo, stats);
  if (r.uniform) return planHarmonicFile(cageIn, cageName, o);  // (it reads the handles again)
  // gridBytes: the weight grids the estimate holds, which a part's own range shrinks
  // (plan_command.cpp): none, since they are streamed block by block (AdaptiveBakeWriter), so a
  // part needs the whole bake's estimate.
  return {r.lanes, c.edgeRefinement(aIn, r.edgeRefinement), r.estimate, 0.0, int(cage.vertexCount())};
}

HarmonicFileResult bakeAdaptiveFile(const Cage& cageIn, const std::string& cageName, const std::string& output,
                                    const HarmonicFileOptions& o, const AdaptiveBakeOptions& aIn) {
  checkHarmonicFileOptions(output, o);
  checkAdaptiveBakeOptions(aIn);
  checkOutputWritable(output, {cageName});
  initializeOpenVdb();
  // Interior control handles (docs/handles.md): the control cage's V + H vertices are solved, a
  // part's range is over them; the adaptive patch takes o.reentrant.
  AdaptiveControls c = adaptiveControls(cageIn, o, aIn);
  const Cage& cage = *c.cage;
  const AdaptiveBakeOptions& a = c.a;
  HarmonicBakeOptions& bo = c.bo;
  HarmonicFileResult result;
  BakeWriteResult& w = result.write;
  HarmonicBake& bake = w.bake;
  // An A-B range is checked before the plan is paid for (i/n needs the plan's block width).
  if (!o.vertices.empty() && o.vertices.find('/') == std::string::npos)
    parseVertexRange(o.vertices, int(cage.vertexCount()), 1);
  PreparedAdaptive prepared = prepareAdaptive(cage, cageName, o, a, bo, bake.stats);
  AdaptivePlan& p = prepared.plan;
  if (prepared.uniform) {
    // (the uniform bake reads the handles again, from o.controls)
    return bakeUniformInstead(cageIn, cageName, output, o, a, p);
  }
  const int lanes = prepared.lanes;
  bake.domain = p.domain;
  result.blockLanes = lanes;
  result.edgeRefinement = c.edgeRefinement(aIn, prepared.edgeRefinement);
  result.estimatedBytes = prepared.estimate;
  bake.stats.estimatedBytes = std::size_t(prepared.estimate);
  // A partial bake (docs/farm.md): the whole bake's plan and blocks, only the range's solved.
  const int V = int(cage.vertexCount());
  const VertexRange range = o.vertices.empty() ? VertexRange{0, V - 1} : parseVertexRange(o.vertices, V, lanes);
  std::unique_ptr<PartChecks> part;
  if (!o.vertices.empty()) part = std::make_unique<PartChecks>(makePartChecks(p));
  // Checks the levels' nodes and leaves and spools the leaf masks; the blocks' grids follow.
  AdaptiveBakeWriter writer(output, p.domain, std::size_t(V), p.levels, o.prune, std::size_t(range.first),
                            std::size_t(range.last));
  const SolveResult solved = solveBlocks(p, cage, bo, lanes, range, part.get(), writer, bake.stats);
  recordSolve(p, solved, result);
  return finishAdaptiveFile(cage, cageName, output, o, bo, a, p, solved, range, part.get(), writer, result);
}

}  // namespace cagebake
