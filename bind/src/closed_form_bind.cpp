// Closed-form binds to BoundWeights (closed_form_bind.h).
#include "cagebake/bind/closed_form_bind.h"

#include <cmath>
#include <cstdio>

#include "cagebake/bake/closed_form_reach.h"
#include "cagebake/bake/green.h"
#include "cagebake/bake/mean_value.h"
#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"
#include "finite_check.h"

namespace cagebake {
namespace {

void requireFinitePoints(const std::vector<Vec3>& points, const std::string& modelName) {
  for (std::size_t p = 0; p < points.size(); ++p)
    if (!std::isfinite(points[p].x) || !std::isfinite(points[p].y) || !std::isfinite(points[p].z))
      throw Error(ExitCode::DataError, modelName, "model point " + std::to_string(p) + " is not finite");
}

// The parts every closed-form bind shares: the rest cage, its fingerprint, all points inside.
BoundWeights startBinding(const Cage& cage, WeightMethod method, std::size_t points) {
  BoundWeights bound;
  bound.method = method;
  bound.cageVertices = cage.vertices;
  bound.cageTriangles = cage.triangles;
  bound.cageFingerprint = cageFingerprint(cage);
  bound.pointFlags.assign(points, kPointInside);
  return bound;
}

}  // namespace

void requireWithinReach(const Cage& cage, const std::vector<Vec3>& at, const std::string& modelName, const char* method,
                        double reach, const std::vector<std::uint32_t>* ids) {
  double away = 0.0;
  const std::int64_t p = firstPointBeyondReach(cage, at, reach, &away);
  if (p < 0) return;
  char text[320];
  std::snprintf(text, sizeof text,
                "model point %zu (%s, %s, %s) is %s cage diagonals from the cage's centre: %s lose precision beyond %s",
                ids ? std::size_t((*ids)[std::size_t(p)]) : std::size_t(p), formatDouble(at[std::size_t(p)].x, 6).c_str(),
                formatDouble(at[std::size_t(p)].y, 6).c_str(), formatDouble(at[std::size_t(p)].z, 6).c_str(),
                formatDouble(away, 4).c_str(), method, formatDouble(reach, 6).c_str());
  throw Error(ExitCode::DataError, modelName, text, "check the model's units and placement against the cage");
}

double estimateClosedFormBindBytes(std::size_t points, std::size_t columns) {
  return double(points) * double(columns) * (8.0 + 8.0 + 4.0) * 1.1 + double(points) * 64.0;
}

BoundWeights bindMeanValue(const Cage& cage, PolygonMesh model, const ClosedFormBindOptions& options,
                           ClosedFormBindReport* report) {
  requireFinitePoints(model.points, options.modelName);
  requireWithinReach(cage, model.points, options.modelName, "mean value coordinates", kMeanValueReach);
  const std::size_t points = model.points.size(), V = cage.vertexCount();
  BoundWeights bound = startBinding(cage, WeightMethod::MeanValue, points);
  std::vector<double> lambda = MeanValueCoordinates(cage).evaluate(model.points, options.progress);
  detail::requireFinite(lambda, V, "mean value coordinate", options.modelName);
  bound.vertexWeights = detail::denseToRows(std::move(lambda), points, V);
  bound.faceWeights.offsets.assign(points + 1, 0);
  bound.model = std::move(model);
  if (report) *report = {};
  return bound;
}

BoundWeights bindPositiveMeanValue(const Cage& cage, PolygonMesh model, std::uint32_t samples,
                                   const ClosedFormBindOptions& options, ClosedFormBindReport* report) {
  requireFinitePoints(model.points, options.modelName);
  requireWithinReach(cage, model.points, options.modelName, "positive mean value coordinates", kMeanValueReach);
  const std::size_t points = model.points.size(), V = cage.vertexCount();
  BoundWeights bound = startBinding(cage, WeightMethod::PositiveMeanValue, points);
  PositiveMeanValueCoordinates::Result r = PositiveMeanValueCoordinates(cage, samples).evaluate(model.points, options.progress);
  detail::requireFinite(r.lambda, V, "positive mean value coordinate", options.modelName);
  ClosedFormBindReport counts;
  for (std::size_t p = 0; p < points; ++p)
    if (!r.inside[p]) {
      bound.pointFlags[p] = kPointExtended;
      ++counts.extended;
    }
  counts.errorBound = r.maxErrorBound;
  counts.rays = r.rays;
  bound.vertexWeights = detail::denseToRows(std::move(r.lambda), points, V);
  bound.faceWeights.offsets.assign(points + 1, 0);
  bound.model = std::move(model);
  if (report) *report = counts;
  return bound;
}

BoundWeights bindGreen(const Cage& cage, PolygonMesh model, const ClosedFormBindOptions& options,
                       ClosedFormBindReport* report) {
  requireFinitePoints(model.points, options.modelName);
  requireWithinReach(cage, model.points, options.modelName, "Green coordinates", kGreenReach);
  const std::size_t points = model.points.size(), V = cage.vertexCount(), T = cage.triangleCount();
  BoundWeights bound = startBinding(cage, WeightMethod::Green, points);
  GreenCoordinates::Result r = GreenCoordinates(cage).evaluate(model.points, options.progress);
  detail::requireFinite(r.omega, V, "Green coordinate", options.modelName);
  detail::requireFinite(r.psi, T, "Green face coordinate", options.modelName);
  ClosedFormBindReport counts;
  for (std::size_t p = 0; p < points; ++p) {
    if (r.kinds[p] == PointKind::Outside) {
      if (options.outside == GreenOutside::Error)
        throw Error(ExitCode::DataError, options.modelName,
                    "model point " + std::to_string(p) + " is outside the cage " + options.cageName,
                    "fix the cage or bind with the outside policy extend", {"outside"});
      bound.pointFlags[p] = kPointExtended;
      ++counts.extended;
    } else if (r.kinds[p] == PointKind::NearSurface) {
      bound.pointFlags[p] = kPointNearSurface;
      ++counts.nearSurface;
    }
  }
  bound.vertexWeights = detail::denseToRows(std::move(r.omega), points, V);
  bound.faceWeights = detail::denseToRows(std::move(r.psi), points, T);
  bound.model = std::move(model);
  if (report) *report = counts;
  return bound;
}

}  // namespace cagebake
