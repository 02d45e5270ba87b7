// Binding a model to a cage mesh with closed-form coordinates: what `cagebake bind CAGE MODEL
// --method mvc|green` and the Python `bind_mean_value` / `bind_green` compute (docs/cli.md
// "bind", docs/coordinates.md). The result is a BoundWeights ready for writeWeightsFile or a
// Deformer: the rest cage, its fingerprint, the model, dense rows (every weight that is not
// exactly zero) and per-point flags.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/weights.h"

namespace cagebake {

// Green coordinates at points outside the cage: Lipman's exterior extension, or an error.
enum class GreenOutside { Extend, Error };

struct ClosedFormBindOptions {
  GreenOutside outside = GreenOutside::Extend;   // Green only
  std::string modelName = "points";              // for messages
  std::string cageName = "cage";
  std::atomic<std::size_t>* progress = nullptr;  // advanced by finished points (may be null)
};

struct ClosedFormBindReport {
  std::size_t extended = 0;     // Green, PMVC: points outside the cage, extended
  std::size_t nearSurface = 0;  // Green: points on or near the cage's surface
  double errorBound = 0.0;      // PMVC: the largest bound on |lambda - exact|_1 over the points
  std::uint64_t rays = 0;       // PMVC: occlusion rays cast
};

// Error(DataError, modelName, "model point P (x, y, z) is D cage diagonals from the cage's
// centre: METHOD lose precision beyond REACH") for the first point farther than `reach` cage
// diagonals from the cage's bounding-box centre (closed_form_reach.h). ids: the points' own
// numbers when `points` is a subset (for the message).
void requireWithinReach(const Cage& cage, const std::vector<Vec3>& points, const std::string& modelName,
                        const char* method, double reach, const std::vector<std::uint32_t>* ids = nullptr);

// Mean value coordinates (Ju et al. 2005) of every model point, inside and outside. Throws the
// reach error above (kMeanValueReach, 1e3 diagonals), Error(DataError) for a non-finite point,
// Error(Internal) for a non-finite coordinate (a bug), std::bad_alloc.
BoundWeights bindMeanValue(const Cage& cage, PolygonMesh model, const ClosedFormBindOptions& options = {},
                           ClosedFormBindReport* report = nullptr);

// Green coordinates (Lipman et al. 2008): vertex weights phi and face weights psi; points
// outside flagged kPointExtended (options.outside Extend) or refused with Error(DataError,
// modelName, "model point P is outside the cage CAGE") (Error). Throws the reach error
// (kGreenReach, 1e8 diagonals), Error(Internal) for a non-finite coordinate, std::bad_alloc.
BoundWeights bindGreen(const Cage& cage, PolygonMesh model, const ClosedFormBindOptions& options = {},
                       ClosedFormBindReport* report = nullptr);

// Positive mean value coordinates (Lipman et al. 2007; bake/positive_mean_value.h) at the given
// sphere resolution (`samples`, PositiveMeanValueCoordinates::kDefaultSamples by default). Points
// outside the cage get the same integral over the faces seen from outside and are flagged
// kPointExtended. Throws the reach error (kMeanValueReach), Error(DataError) for a non-finite
// point, std::invalid_argument for samples out of range, Error(Internal) for a non-finite
// coordinate or an Embree failure, std::bad_alloc.
BoundWeights bindPositiveMeanValue(const Cage& cage, PolygonMesh model, std::uint32_t samples,
                                   const ClosedFormBindOptions& options = {}, ClosedFormBindReport* report = nullptr);

// Bytes a closed-form bind of `points` points over `columns` coordinates needs at its peak
// (dense rows while computing plus the sparse copy written): the CLI's --max-memory estimate.
double estimateClosedFormBindBytes(std::size_t points, std::size_t columns);

}  // namespace cagebake
