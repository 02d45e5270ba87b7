// Binding points to a harmonic bake: trilinear sampling of the saved weight grids, no solve.
//
//   const HarmonicBakeFile bake = HarmonicBakeFile::open("ogre128.vdb");
//   HarmonicBindOptions options;            // outside: Nearest, threshold 1e-8, all influences
//   options.maxInfluences = 16;
//   HarmonicBindReport report;
//   const BoundWeights bound = bindHarmonic(bake, std::move(model), options, &report);
//   // writeWeightsFile(...), Deformer(bound).deform(posed, out)
//
// Per point x, with u = (x - origin) / voxelSize in index space, the cell's 8 corners
// c = floor(u) + {0,1}^3 and trilinear weights t_c (docs/runtime.md):
//
//   inside   <=>  the winding number of the bake's rest cage around x is >= 1/2: in a cell the
//                 surface does not touch, the sign of cage.sdf at its corner (the bake's exact
//                 classification); in a cell it may touch (BakeSamples::cellCutAt), the winding
//                 number itself
//   a_i      =  sum_c t_c w_i(c)        when x is at least delta = 2 voxels from the cage (all
//                                        8 corners are then interior samples)
//   a        =  (1 - s) h(p) + s a(y)   within delta of the cage ("near the surface"): p the
//               closest point of the cage, h(p) its hat weights (barycentric on its triangle),
//               y = p + min(delta, L) (x - p)/|x - p| (L: where that ray meets the cage again),
//               s = |x - p| / |y - p|, a(y) the hat weights at the hit when L < delta, else
//               the same rule at y (recursively, at most 8 levels; then trilinear there if its
//               corners are interior samples, else the two walls' hats on the line through it)
//   kept     =  { i : |a_i| >= threshold * |sum_j a_j| }
//   w_i      =  a_i / sum_{j in kept} a_j  for i in kept   (so sum w = 1 to rounding)
//   then, with maxInfluences K > 0, at most K of them (influence_limit.h): influenceChoice Fit
//   (the default) refits the K largest to reproduce x (sum w = 1, w >= 0); Largest keeps the K
//   largest |a_i| (ties: the smaller vertex index), renormalised
//
// Guarantees inside (before sparsification): a = h(x) on the cage (to rounding), sum a = 1 and
// sum a_i v_i = x to the bake's accuracy at interior samples (1e-6, 1e-5 x diagonal; measured
// ~1e-7, ~1e-8), a_i >= the smallest stored interior weight (>= -1e-7), continuous across
// d = delta; across the medial axis near convex cage edges the closest point jumps and so can
// a, by O(delta / edge length) (measured in docs/runtime.md).
//
// A deep inside point whose cell has no corner with weights (a damaged bake only) takes the
// nearest inside sample's weights. Points outside follow HarmonicBindOptions::outside:
//   Error    - Error(DataError, pointsName, "model point P is outside the cage ...") naming
//              the first one (smallest index);
//   Nearest  - the stored weights of the nearest inside sample (BakeSamples::nearestInsideRow),
//              sparsified as above; flagged kPointExtended;
//   Defer    - an empty row, flagged kPointExtended and listed in outsidePoints, for the caller
//              to fill (the CLI fills them with mean value coordinates: spliceRows below).
//
// A point's weights depend only on the point and the bake (never on the other points, the
// order, the batch or the thread count): rebinding an edited model gives bitwise-identical
// weights for its unchanged vertices. TBB-parallel over points; allocation-free per point.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/weights.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/runtime/influence_limit.h"

namespace cagebake {

enum class OutsidePolicy { Error, Nearest, Defer };

struct HarmonicBindOptions {
  OutsidePolicy outside = OutsidePolicy::Nearest;
  // Relative to |sum_j a_j| (which is 1 to ~1e-7): smaller weights are dropped. 1e-8 keeps the
  // dropped weight below 1e-8 x #V of the total, under the float storage error's order.
  double threshold = kDefaultThreshold;
  // Keep at most this many weights per point, chosen by influenceChoice; 0 keeps every one.
  int maxInfluences = 0;
  InfluenceChoice influenceChoice = InfluenceChoice::Auto;
  std::string pointsName;                        // the model's name, for messages
  std::string bakeName;                          // the bake's name, for messages
  std::atomic<std::size_t>* progress = nullptr;  // advanced by finished points

  static constexpr double kDefaultThreshold = 1e-8;
};

struct HarmonicBinding {
  SparseRows weights;                     // #points rows over #V cage vertices
  std::vector<std::uint8_t> flags;        // PointFlag per point
  std::vector<std::uint32_t> outsidePoints;  // every point classified outside, increasing
};

struct HarmonicBindReport {
  std::size_t points = 0;
  std::size_t outside = 0;        // classified outside (whatever the policy did)
  std::size_t nearSurface = 0;    // inside, within delta of the cage (blended, flag kPointNearSurface)
  std::size_t missingCorners = 0; // inside, deeper, with a cell corner without weights (a damaged bake)
  std::size_t blendCapped = 0;    // near the surface, blend stopped at its level cap (see above)
  std::size_t exactTests = 0;     // classified by the winding number (near the surface)
  std::size_t firstOutside = 0;   // valid when outside > 0
  double seconds = 0.0;
};

// The bake's rest cage, fingerprint and method Harmonic, the model, the weights and flags.
// Throws Error(DataError) for a non-finite point or (policy Error) a point outside.
BoundWeights bindHarmonic(const HarmonicBakeFile& bake, PolygonMesh model, const HarmonicBindOptions& options,
                          HarmonicBindReport* report = nullptr);

// The same for bare points, without the BoundWeights around them.
HarmonicBinding bindHarmonicPoints(const HarmonicBakeFile& bake, const std::vector<Vec3>& points,
                                   const HarmonicBindOptions& options, HarmonicBindReport* report = nullptr);

// The inside test above, and the winding number of the bake's rest cage around x.
bool insideBakeCage(const HarmonicBakeFile& bake, const Vec3& x);
double bakeWindingNumber(const HarmonicBakeFile& bake, const Vec3& x);
// Trilinear cage.sdf at x (world space), world units. Exposed for tests and tools.
double bakeSignedDistance(const BakeSamples& samples, const Vec3& x);
// Un-normalised trilinear weights a_i at x into out[0 .. #V) (zeros off the valued samples);
// returns the sum of t_c over the corners that had weights.
double sampleBakeWeights(const BakeSamples& samples, const Vec3& x, double* out);

// The sparsification above, for one dense row of `count` weights (any source: the CLI uses it
// for mean value rows too): appends the kept columns (increasing) and values to `rows`.
// `scratch` needs `count` entries.
void appendSparsifiedRow(const double* dense, std::size_t count, double threshold, int maxInfluences,
                         SparseRows& rows, std::uint32_t* scratch);

// Replaces the rows of `points` (increasing indices) by the rows of `replacement` (one per
// listed point, in that order); every other row is kept as it is.
SparseRows spliceRows(const SparseRows& base, const std::vector<std::uint32_t>& points, const SparseRows& replacement);

}  // namespace cagebake
