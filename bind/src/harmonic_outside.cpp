// The harmonic bind's mean value outside and wild-weight check (harmonic_outside.h).
#include "cagebake/bind/harmonic_outside.h"

#include <algorithm>
#include <cstdio>

#include "cagebake/bake/closed_form_reach.h"
#include "cagebake/bake/mean_value.h"
#include "cagebake/bind/closed_form_bind.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/number_text.h"
#include "finite_check.h"

namespace cagebake {

BoundWeights bindHarmonicWithOutside(const HarmonicBakeFile& bake, PolygonMesh model, const HarmonicBindOptions& options,
                                     HarmonicBindReport* report) {
  BoundWeights bound = bindHarmonic(bake, std::move(model), options, report);
  if (options.outside == OutsidePolicy::Defer) {
    std::vector<std::uint32_t> outsidePoints;
    for (std::size_t p = 0; p < bound.pointFlags.size(); ++p)
      if (bound.pointFlags[p] & kPointExtended) outsidePoints.push_back(std::uint32_t(p));
    if (!outsidePoints.empty()) {
      // Mean value coordinates of the bake's own rest cage for the points outside.
      const BakeMetadata& meta = bake.metadata();
      const Cage cage = makeCage(TriangleMesh{meta.cageVertices, meta.cageTriangles}, options.bakeName);
      const std::size_t V = cage.vertexCount();
      std::vector<Vec3> at;
      at.reserve(outsidePoints.size());
      for (std::uint32_t p : outsidePoints) at.push_back(bound.model.points[p]);
      requireWithinReach(cage, at, options.pointsName, "mean value coordinates", kMeanValueReach, &outsidePoints);
      const std::vector<double> lambda = MeanValueCoordinates(cage).evaluate(at);
      detail::requireFinite(lambda, V, "mean value coordinate", options.pointsName, &outsidePoints);
      // With --max-influences, the K weights are chosen as the harmonic rows' (influence_limit.h).
      SparseRows rows;
      std::vector<std::uint32_t> scratch(V);
      for (std::size_t k = 0; k < at.size(); ++k)
        appendSparsifiedRow(lambda.data() + k * V, V, options.threshold, 0, rows, scratch.data());
      if (options.maxInfluences > 0) {
        BoundWeights outside;
        outside.cageVertices = meta.cageVertices;
        outside.cageTriangles = meta.cageTriangles;
        outside.model.points = at;
        outside.vertexWeights = std::move(rows);
        rows = limitInfluences(outside, options.maxInfluences, options.influenceChoice);
      }
      bound.vertexWeights = spliceRows(bound.vertexWeights, outsidePoints, rows);
    }
  }
  detail::requireFinite(bound.vertexWeights.values, 1, "harmonic weight", options.pointsName);
  return bound;
}

std::size_t countWildWeights(const BoundWeights& bound, double margin, double* lo, double* hi) {
  std::size_t wild = 0;
  double low = 0.0, high = 1.0;
  const SparseRows& w = bound.vertexWeights;
  for (std::size_t p = 0; p < w.rows(); ++p) {
    if (bound.pointFlags[p] & kPointExtended) continue;
    bool out = false;
    for (std::uint64_t e = w.offsets[p]; e < w.offsets[p + 1]; ++e) {
      low = std::min(low, w.values[e]);
      high = std::max(high, w.values[e]);
      out = out || w.values[e] < -margin || w.values[e] > 1.0 + margin;
    }
    wild += out;
  }
  if (lo) *lo = low;
  if (hi) *hi = high;
  return wild;
}

// Harmonic weights far outside [0, 1] at points inside the cage come from the band's linear
// extrapolation across a feature thinner than about half a voxel (docs/harmonic.md "Exterior
// band"); the warning says so, with the cure.
std::string wildWeightWarning(const BoundWeights& bound) {
  double lo = 0.0, hi = 1.0;
  const std::size_t wild = countWildWeights(bound, kWildWeightMargin, &lo, &hi);
  if (!wild) return {};
  const std::string range = formatDouble(lo, 3) + " to " + formatDouble(hi, 3);
  return std::to_string(wild) + " points inside the cage got weights outside [-0.5, 1.5] (" + range +
         "): the cage is thinner than a voxel of the bake near them; rebake with a higher --resolution";
}

}  // namespace cagebake
