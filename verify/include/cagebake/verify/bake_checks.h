// The numerical checks `cagebake verify` makes of a bake (docs/verify.md): measurements over a
// BakeGridTable (bake_grid_table.h) and their thresholds.
//
//   const BakeGridTable t = loadBakeGrids("cube.vdb");
//   const Cage cage = cageOfBake(t);
//   const SampleFigures s = measureSamples(t, cage);
//   std::vector<BakeCheck> checks = sampleChecks(t, s, BakeThresholds{});
//
// All measurements are deterministic (sequential reductions in sample order, or parallel with
// results combined in a fixed order) and independent of the thread count.
//
// Positions: x of sample (i, j, k) is origin + voxelSize (i, j, k). Linear precision is
// measured as |sum_i w_i (v_i - c) - (x - c)| / diagonal with c the centre of the rest cage's
// bounding box and diagonal its diagonal (Cage::diagonal): the same as |sum_i w_i v_i - x| when
// sum w = 1, but independent of where the cage sits (far from the origin, float weights would
// otherwise turn 6e-8 rounding into |x| x 6e-8).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/weights.h"
#include "cagebake/verify/bake_grid_table.h"

namespace cagebake {

// Default thresholds; each is a `cagebake verify` option (docs/verify.md says why each).
struct BakeThresholds {
  double maxUnityError = 1e-6;           // --max-unity-error: |sum w - 1| at interior samples
  double maxBandUnityError = 1e-5;       // --max-band-unity-error: |sum w - 1| at exterior-band samples
  double maxBandLinearError = 1e-4;      // --max-band-linear-error: relative to the diagonal, band samples
  double minWeight = -1e-7;              // --min-weight: smallest w_i at interior samples
  double maxWeight = 1.0 + 1e-7;         // --max-weight: largest w_i at interior samples
  double maxLinearError = 1e-5;          // --max-linear-error: relative to the diagonal
  double maxResidual = -1.0;             // --max-residual: < 0 means the file's residual_target
  double maxOutsideFraction = 0.0;       // --max-outside-fraction: model points without bake data
  // Against a golden bake: regression bars (the same cage and options agree to the solver's
  // tolerance); comparing other resolutions needs looser bars (docs/verify.md gives figures).
  double maxWeightDifference = 1e-5;       // --max-weight-difference: max |w_i - golden w_i|
  double maxRmsWeightDifference = 1e-6;    // --max-rms-weight-difference
  double maxDeformationDifference = 1e-5;  // --max-deformation-difference: relative to the diagonal
};

// One check: passed when value <= threshold (or >= for a lower bound).
struct BakeCheck {
  std::string key;        // "partition_of_unity", ... (JSON)
  std::string name;       // "partition of unity", ... (messages, report)
  std::string quantity;   // what value is: "max |sum w - 1|"
  double value = 0.0;
  double threshold = 0.0;
  bool lowerBound = false;  // passed when value >= threshold
  std::string where;      // "at sample (3, 4, 5)", "" when not located
  bool passed = false;
  // "<name>: <quantity> = <value> <where> exceeds <threshold>" (or "is below").
  std::string failureText() const;
};

// The rest cage of the bake's metadata, validated (Error(DataError, path) when it is not a cage).
Cage cageOfBake(const BakeGridTable& table);

// Over every interior sample, from the stored (float) weights.
struct SampleFigures {
  std::size_t interiorSamples = 0;
  std::size_t valuedSamples = 0;       // rows: interior + band
  std::size_t nonFinite = 0;           // stored values (interior and band) that are NaN or infinite
  double maxUnityError = 0.0;          // max |sum_i w_i - 1|
  std::int64_t worstUnitySample = -1;  // flat sample index
  double minWeight = 0.0, maxWeight = 0.0;
  std::int64_t minWeightSample = -1, maxWeightSample = -1;
  std::size_t minWeightVertex = 0, maxWeightVertex = 0;
  double maxLinearError = 0.0;         // relative to the diagonal
  std::int64_t worstLinearSample = -1;
  std::vector<double> linearErrors;    // per interior sample in row order, relative
  // The exterior band (valued samples with cage.sdf >= 0: what trilinear sampling reads beside
  // the surface), from the stored values too.
  std::size_t bandSamples = 0;
  double bandMaxUnityError = 0.0;      // max |sum_i w_i - 1|
  std::int64_t worstBandUnitySample = -1;
  // Linear precision at the band samples trilinear sampling reads for points inside the cage (a
  // corner of a cell with an interior corner, or of a cell the surface may touch); the others
  // (averaged around features thinner than half a voxel, not linear-exact) are only reported.
  std::size_t bandReadableSamples = 0;
  double bandMaxLinearError = 0.0;     // relative to the diagonal
  std::int64_t worstBandLinearSample = -1;
  double bandUnreadMaxLinearError = 0.0;
  double bandMinWeight = 0.0, bandMaxWeight = 0.0;  // reported (extrapolated values leave [0, 1])
};
SampleFigures measureSamples(const BakeGridTable& table, const Cage& cage);

// The solver's figures from the metadata.
struct ResidualFigures {
  double residualTarget = 0.0;             // the file's residual_target
  double threshold = 0.0;                  // --max-residual, or residualTarget
  double maxResidual = 0.0;                // the file's max_residual
  bool perVertexKnown = false;             // solver_stats.residual_per_vertex parsed, one per vertex
  std::vector<double> residualPerVertex;   // solver_stats.residual_per_vertex
  std::vector<std::size_t> unconverged;    // vertices whose residual exceeds the threshold
};
ResidualFigures measureResiduals(const BakeGridTable& table, double maxResidual);

// Trilinear weights at a world position from the stored grids (OpenVDB's BoxSampler rule: the
// 8 samples of the cell around x, a missing sample reading 0). `raw` gets the 8-corner blend,
// `normalised` raw / sum(raw). Returns the number of corners with stored values (0: no data).
int trilinearWeights(const BakeGridTable& table, const Vec3& x, std::vector<double>& raw,
                     std::vector<double>& normalised);

// Inside the closed cage: generalised winding number > 1/2 (sum of the triangles' solid angles).
bool insideCage(const Cage& cage, const Vec3& x);

// --model: the model's points sampled from the bake. `bound` (optional, one row per point over
// the cage vertices, flags PointFlag): the weights `bind` gives them (the CLI passes
// bindHarmonicPoints' rows, threshold 0), from which linear precision and the smallest weight
// are measured at the points inside; without it, the normalised trilinear weights of the stored
// grids (trilinearWeights).
struct BoundRows {
  const SparseRows* weights = nullptr;
  const std::vector<std::uint8_t>* flags = nullptr;
};
struct ModelFigures {
  std::string file;
  std::size_t points = 0;
  std::size_t outside = 0;          // outside the cage
  std::size_t withoutData = 0;      // inside, but no stored sample in their cell
  double outsideFraction = 0.0;     // (outside + withoutData) / points
  std::size_t firstUncovered = 0;   // first such point (when any)
  double maxLinearError = 0.0;      // covered points, normalised weights, relative to the diagonal
  std::size_t worstLinearPoint = 0;
  double maxRawUnityError = 0.0;    // |sum raw - 1| before normalising (reported, not checked)
  double minWeight = 0.0;           // smallest weight at the covered points (bound rows when given)
  std::size_t minWeightPoint = 0;
  double maxUnityError = 0.0;       // max |sum w - 1| of the bound rows (0 without them)
};
ModelFigures measureModel(const BakeGridTable& table, const Cage& cage, const std::string& file,
                          const std::vector<Vec3>& points, const BoundRows& bound = {});

// --against GOLDEN: the golden bake at this bake's interior samples.
struct GoldenFigures {
  std::string file;
  bool sameLayout = false;             // identical voxel size, origin and dims: compared sample by sample
  std::size_t commonSamples = 0;       // interior here and covered by the golden (see docs/verify.md)
  std::size_t skippedSamples = 0;      // interior here but not in the golden
  double maxWeightDifference = 0.0;    // max |w_i - g_i|
  std::int64_t worstSample = -1;
  std::size_t worstVertex = 0;
  double rmsWeightDifference = 0.0;    // over common samples x vertices
  int poses = 0;
  double maxDeformationDifference = 0.0;  // max |x'_w - x'_g| / diagonal over samples and poses
  double rmsDeformationDifference = 0.0;
  std::int64_t worstDeformationSample = -1;
  int worstPose = -1;
};
// Throws Error(DataError, golden.path) when the golden's cage fingerprint differs.
GoldenFigures compareWithGolden(const BakeGridTable& table, const BakeGridTable& golden, const Cage& cage);

// The test poses of --against: displacements d_i of the rest cage's vertices (the posed cage is
// c_i + d_i), smooth in space: d_i = 0.1 diagonal (sin(2 pi f_a . q_i + phi_a))_a, q_i = (c_i -
// centre) / diagonal, with frequencies |f| in [0.5, 1.5] and phases from a fixed-seed mt19937.
constexpr int kGoldenPoses = 3;
std::vector<Vec3> testPoseDisplacement(const Cage& cage, int pose);

// The checks, in report order.
std::vector<BakeCheck> sampleChecks(const BakeGridTable& table, const SampleFigures& s, const BakeThresholds& t);
std::vector<BakeCheck> residualChecks(const ResidualFigures& r);
std::vector<BakeCheck> modelChecks(const ModelFigures& m, const BakeThresholds& t);
std::vector<BakeCheck> goldenChecks(const BakeGridTable& table, const GoldenFigures& g, const BakeThresholds& t);

// "(i, j, k)" of a flat sample index.
std::string sampleText(const BakeGridTable& table, std::int64_t sample);

// A figure as verify's messages and report print it: scientific, `digits` after the point
// ("1.23e-07" for 3).
std::string scientific(double v, int digits = 3);

}  // namespace cagebake
