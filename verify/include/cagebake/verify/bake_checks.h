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
  // Version 2: the stored value of a node on a level interface (a hanging node, or a node where
  // a finer and a coarser level coincide) against the coarser level's trilinear field there, and
  // the runtime's weights just either side of an interface; float storage makes ~1e-7.
  double maxInterfaceJump = 1e-6;        // --max-interface-jump
  // A tetrahedral cage (4 vertices): harmonic coordinates are its barycentric coordinates.
  double maxBarycentricError = 1e-5;     // --max-barycentric-error: max |w_i - lambda_i|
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

// Over every interior sample, from the stored (float) weights. Version 2: level 0's rows and
// every stored node of the coarse levels (all of which the runtime samples inside the cage);
// a worst sample of a coarse level is given by its fine sample and the level (*Level fields).
struct LevelSampleFigures {
  int level = 0;
  std::size_t storedSamples = 0;    // rows of the level (level 0: interior + band)
  std::size_t interiorSamples = 0;
  double maxUnityError = 0.0, minWeight = 0.0, maxWeight = 0.0, maxLinearError = 0.0;
};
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
  int worstUnityLevel = 0, minWeightLevel = 0, maxWeightLevel = 0, worstLinearLevel = 0;
  std::vector<LevelSampleFigures> levels;  // one per level (version 1: level 0 only)
  // Tetrahedral cages only (4 vertices): max |w_i - lambda_i| (barycentric) at interior samples.
  bool tetrahedron = false;
  double maxBarycentricError = 0.0;
  std::int64_t worstBarycentricSample = -1;
  int worstBarycentricLevel = 0;
  std::vector<double> linearErrors;    // per interior sample in row order (level 0, then coarse levels), relative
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

// Version 2: continuity across level interfaces, from the stored values. Every stored node of a
// level j whose position lies in (or on) a leaf cell of a coarser level k is compared with level
// k's trilinear field there (the 8 corners of that leaf): a node coinciding with a level-k node
// (every coordinate a multiple of 2^k) must hold the same values, a hanging node (on a leaf's face
// or edge) their interpolation. This is what makes the runtime's sampling continuous: inside a
// leaf it reads that leaf's corners, and a finer cell beside it reads nodes that agree with them
// on the shared face.
struct InterfaceFigures {
  std::size_t comparedNodes = 0;     // nodes in or on a coarser leaf cell
  std::size_t coincidentNodes = 0;   // of which at a coarser level's node
  std::size_t hangingNodes = 0;      // of which on a face or edge
  double maxJump = 0.0;              // max |w_i(node) - coarse field_i(node)|
  std::int64_t worstSample = -1;     // fine flat index of the worst node
  int worstLevel = 0, worstCoarseLevel = 0;
  std::size_t worstVertex = 0;
};
InterfaceFigures measureInterfaces(const BakeGridTable& table);

// Version 2: points on level interfaces for the runtime checks (cagebake verify, docs/verify.md):
// on a face of a coarse leaf cell whose neighbour across it is not a leaf of the same level, at a
// uniformly random position on the face (mt19937, fixed seed: deterministic), with the face's
// outward unit normal. Up to `count` (fewer when the bake has fewer such faces to draw from).
struct InterfaceProbe {
  Vec3 point, normal;
  int coarseLevel = 1;
};
std::vector<InterfaceProbe> interfaceProbes(const BakeGridTable& table, std::size_t count, unsigned seed = 15u);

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
// Version 2: the runtime's rule (runtime/bake_levels.h): the finest level whose cell holding x
// has every corner with a non-zero trilinear weight stored (8 is returned), else level 0's
// valued corners as above.
int trilinearWeights(const BakeGridTable& table, const Vec3& x, std::vector<double>& raw,
                     std::vector<double>& normalised);

// Version 2: the level the runtime samples at fine sample `fine` and its weights there: 0 when
// level 0 stores an interior row there (w = that row); else the finest coarse level with a leaf
// cell holding the sample (w = that leaf's trilinear field there); -1 otherwise (w untouched).
// For version 1: 0 at interior rows, else -1.
int sampleLevel(const BakeGridTable& table, const std::array<std::int32_t, 3>& fine, std::vector<double>& w);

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
// Version 2 only: interface_continuity (stored values).
std::vector<BakeCheck> interfaceChecks(const BakeGridTable& table, const InterfaceFigures& f, const BakeThresholds& t);
// A check as the others are built (for the CLI's runtime checks).
BakeCheck makeBakeCheck(std::string key, std::string name, std::string quantity, double value, double threshold,
                        std::string where = {}, bool lowerBound = false);
std::vector<BakeCheck> residualChecks(const ResidualFigures& r);
std::vector<BakeCheck> modelChecks(const ModelFigures& m, const BakeThresholds& t);
std::vector<BakeCheck> goldenChecks(const BakeGridTable& table, const GoldenFigures& g, const BakeThresholds& t);

// "(i, j, k)" of a flat sample index; with level > 0 also " (level k node (I, J, K))".
std::string sampleText(const BakeGridTable& table, std::int64_t sample, int level = 0);

// A figure as verify's messages and report print it: scientific, `digits` after the point
// ("1.23e-07" for 3).
std::string scientific(double v, int digits = 3);

}  // namespace cagebake
