// The harmonic bake pipeline without file output: domain -> voxelisation -> Laplace system ->
// MGPCG over blocks of cage vertices -> exterior band (docs/harmonic.md). OpenVDB-free: the
// caller receives each vertex's values through a sink (the CLI turns them into grids).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/exterior_band.h"
#include "cagebake/bake/interrupter.h"
#include "cagebake/bake/mgpcg.h"
#include "cagebake/bake/reentrant_patch.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

struct HarmonicBake;
struct ControlHandles;

struct BakeBlock {
  int firstVertex = 0;
  int lanes = 0;
  int iterations = 0;
  double seconds = 0.0;  // assembling and solving this block
};

struct HarmonicBakeOptions {
  int resolution = kDefaultResolution;
  int margin = kDefaultMargin;
  // Per-lane stop (docs/harmonic.md "Stopping"): ||D^-1 r||_inf <= residualFactor * tolerance *
  // ||D^-1 b||_inf. tolerance is the accuracy asked of the weights; residualFactor converts it
  // to a residual target (the error is larger than the residual by the condition of A).
  double tolerance = 1e-6;
  double residualFactor = 1e-3;
  int maxIterations = 200;
  int blockLanes = 16;
  // A cut closer than this (fraction of a voxel) makes its sample Dirichlet: 1e-5 keeps the
  // perturbation of linear data at 1e-5 voxel (1e-3 cost up to ~1e-5 x diagonal at 64, measured).
  double tinyTheta = 1e-5;
  // A 2x finer patch around re-entrant edges (reentrant_patch.h); off: the plain grid.
  bool refineReentrant = true;
  ReentrantPatchOptions reentrant;
  // progress(vertices solved, total vertices, iterations of the last block)
  std::function<void(int, int, int)> progress;
  // Asked after the voxelisation, after the system and after every block (then after progress);
  // true stops the bake with Cancelled (interrupter.h). Not owned; null: never interrupted.
  Interrupter* interrupter = nullptr;
  // A partial bake (docs/farm.md): only the blocks of lane-width vertices that hold a vertex of
  // [firstVertex, lastVertex] (inclusive; lastVertex < 0: the last) are solved, whole, so every
  // block and lane report is the whole bake's; the sink sees only vertices of the range.
  int firstVertex = 0;
  int lastVertex = -1;
  // Called after every solved block with its partial check sums over the valued samples, in
  // valued order: unity[i] = sum over the block's lanes of w, linear[3i..3i+2] = sum of
  // w (v - c) (c the bounding-box centre), each summed from 0 in lane order. The bake's own
  // sums add these block by block in block order, so a merge of parts reproduces them exactly.
  std::function<void(const BakeBlock&, const double* unity, const double* linear, const HarmonicBake&)> blockSums;
  // Interior control handles (control_handles.h): the cage given to bakeHarmonic is then the
  // control cage (makeControlCage) and the handles' samples become Dirichlet (addHandleSamples;
  // errors name handlesPath). No re-entrant patch with handles (its finer grid knows no
  // handles). Not owned; null: no handles (the bake is bitwise what it was without this).
  const ControlHandles* handles = nullptr;
  std::string handlesPath;
};

struct HarmonicBakeStats {
  std::int64_t samples = 0;           // grid samples (dims product)
  std::int64_t insideSamples = 0;     // classified inside
  std::int64_t unknowns = 0;          // solved for
  std::int64_t dirichletSamples = 0;  // inside samples on the surface (tiny-theta rule), and handle samples
  std::int64_t handleSamples = 0;     // samples made Dirichlet by control handles
  double handleMinValue = 0.0;        // the smallest entry of their value rows (control_handles.h)
  std::int64_t bandSamples = 0;       // exterior samples with extrapolated values
  std::int64_t wallBand = 0;          // band samples from the two crossings of a sub-voxel wall
  std::int64_t thinGhostBand = 0;     // band samples by small-theta ghost values (thin features)
  std::int64_t planeBand = 0;         // band samples by parallelogram completion (thin features)
  std::int64_t averagedBand = 0;      // band samples by the neighbour mean (thin features)
  std::int64_t unresolvedBand = 0;
  std::int64_t crossings = 0;
  std::int64_t cuts = 0;
  std::int64_t repairedSegments = 0;
  std::int64_t refinedUnknowns = 0;   // unknowns of the re-entrant patch (2x finer)
  std::int64_t refinedSamples = 0;    // bake samples that take the patch's values
  bool refinementOverBudget = false;  // re-entrant edges, but a patch too large to refine
  std::string refinementError;        // why the patch could not be built (then the plain grid)
  int levels = 0;
  int maxIterations = 0;              // over blocks
  double maxResidual = 0.0;           // worst lane, stopping norm
  double maxUnityError = 0.0;         // max |sum_i w_i - 1| over interior samples (double solution)
  double maxLinearError = 0.0;        // max |sum_i w_i (v_i - c) - (x - c)| over interior samples,
                                      // world units, c the bounding-box centre
  double secondsVoxelize = 0.0, secondsSystem = 0.0, secondsSolve = 0.0, secondsBand = 0.0, secondsRefine = 0.0;
  double secondsBuffers = 0.0;  // allocating the solve's workspace and block buffers
  std::size_t estimatedBytes = 0;
};

// The a-posteriori figures of one interior sample (harmonic_bake.cpp and the merge of partial
// bakes use this one definition, so both give the same bits): |unity - 1| and
// |linear - (x - c)|, x the sample's world position, c `centre`.
inline void foldSampleCheck(const BakeDomain& domain, std::int64_t sample, const Vec3& centre, double unity,
                            const double* linear, double& unityError, double& linearError) {
  std::int32_t si, sj, sk;
  domain.coordinates(sample, si, sj, sk);
  const Vec3 p = domain.toWorld(Vec3(si, sj, sk)) - centre;
  unityError = std::max(unityError, std::fabs(unity - 1.0));
  linearError = std::max(linearError, norm(Vec3(linear[0], linear[1], linear[2]) - p));
}

// The band planner's counts (band samples and how each pass resolved them) into `stats`; the
// uniform and the adaptive bake report the same keys.
inline void recordBandCounts(const harmonic::ValuedSamples& valued, HarmonicBakeStats& stats) {
  stats.bandSamples = valued.bandSamples;
  stats.unresolvedBand = valued.unresolvedBand;
  stats.averagedBand = valued.averagedBand;
  stats.thinGhostBand = valued.thinGhostBand;
  stats.wallBand = valued.wallBand;
  stats.planeBand = valued.planeBand;
}

struct HarmonicBake {
  BakeDomain domain;
  harmonic::ValuedSamples valued;                 // the samples every vertex has a value at
  std::vector<harmonic::LaneReport> vertexReports;  // one per cage vertex
  std::vector<BakeBlock> blocks;
  HarmonicBakeStats stats;
};

// Peak bytes the bake will allocate (the pipeline, not the output grids), before it starts:
// unknowns from the cage's volume, crossings from its projected area.
std::size_t estimateHarmonicBakeBytes(const Cage& cage, const BakeDomain& domain, const HarmonicBakeOptions& options);
// Bytes of the output grids (OpenVDB), one per vertex plus cage.sdf: leaves over the cage's
// volume and surface band, and the internal nodes every grid allocates (see the definition).
std::size_t estimateBakeGridBytes(const Cage& cage, const BakeDomain& domain);
// Bytes of writing the table section beside those grids (bake_writer.h writeTable): the grids'
// values copied out and the dense table, 2 x 2 KB per valued leaf and cage vertex.
std::size_t estimateBakeTableBytes(const Cage& cage, const BakeDomain& domain);

// Vertices solved together when memory allows: options.blockLanes capped at the vertex count,
// rounded down to a width with a compiled solver kernel (1, 4, 8, 16, 32, 64), so that only the
// last block is zero-padded (Mgpcg pads other widths; padding ManHead's 12 lanes to 16 cost a
// third more solver memory at 128, blocks of 8 + 4 cost none and solve as fast).
int harmonicBlockWidth(const Cage& cage, const HarmonicBakeOptions& options);

// The widest block of cage vertices to solve together (harmonicBlockWidth, else the narrower compiled widths 16, 8, 4, 1) whose estimateHarmonicBakeBytes plus
// extraBytes is at most limitBytes; 0 when even one vertex at a time is over. The width changes
// memory and speed, not the weights: every lane's arithmetic is its own (tested bitwise).
int widestBlockWithin(const Cage& cage, const BakeDomain& domain, HarmonicBakeOptions options, double extraBytes,
                      double limitBytes);

// The highest resolution <= options.resolution whose bake (some block width, plus the output
// grids) fits limitBytes; 0 when not even kMinResolution does. What a refused bake can ask for.
int highestResolutionWithin(const Cage& cage, const HarmonicBakeOptions& options, double limitBytes);

// Runs the bake. sink(vertex, values) is called once per cage vertex in vertex order, from the
// calling thread, with bake.valued.size() values (double, valued-sample order); `bake` is
// complete except for the reports of later vertices. Throws std::invalid_argument for bad
// options, std::bad_alloc if memory runs out, Cancelled when options.interrupter says so.
HarmonicBake bakeHarmonic(const Cage& cage, const HarmonicBakeOptions& options,
                          const std::function<void(int, const double*, const HarmonicBake&)>& sink);

}  // namespace cagebake
