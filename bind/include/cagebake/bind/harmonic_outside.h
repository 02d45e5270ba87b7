// The harmonic bind's policy beyond the runtime (docs/runtime.md "Outside policies"): points
// outside the bake's cage get mean value coordinates of its rest cage (`--outside mvc`), and a
// check for weights far outside [0, 1] (a cage thinner than a voxel). The CLI and the Python
// module's `bind` both call these.
#pragma once

#include <cstddef>
#include <string>

#include "cagebake/grids/weights.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake {

// bindHarmonic (binder.h); with options.outside Defer, the points outside then get the mean
// value coordinates of the bake's rest cage, sparsified like harmonic rows (threshold,
// maxInfluences) and spliced in: every point keeps kPointExtended. Throws what bindHarmonic
// throws, and for Defer the reach error of requireWithinReach (closed_form_bind.h: a point
// beyond 1e3 cage diagonals, Error(DataError, options.pointsName)), Error(Internal) for a
// non-finite weight (a bug).
BoundWeights bindHarmonicWithOutside(const HarmonicBakeFile& bake, PolygonMesh model, const HarmonicBindOptions& options,
                                     HarmonicBindReport* report = nullptr);

// How far outside [0, 1] a bound harmonic weight may go before bind warns (resolved cages ~0.1).
constexpr double kWildWeightMargin = 0.5;

// Points inside the cage (not kPointExtended) with a weight below -margin or above 1 + margin;
// *lo / *hi get the smallest and largest weight of those points (with 0 and 1).
std::size_t countWildWeights(const BoundWeights& bound, double margin = kWildWeightMargin, double* lo = nullptr,
                             double* hi = nullptr);

// The warning bind prints for them ("N points inside the cage got weights outside [-0.5, 1.5]
// (LO to HI): ... rebake with a higher --resolution"), or "" when there are none.
std::string wildWeightWarning(const BoundWeights& bound);

}  // namespace cagebake
