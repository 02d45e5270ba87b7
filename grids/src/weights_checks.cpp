#include "cagebake/grids/weights_checks.h"

#include <algorithm>
#include <cmath>

namespace cagebake {

WeightChecks checkWeights(const BoundWeights& w) {
  WeightChecks c;
  const auto& cage = w.cageVertices;
  // The same diagonal as Cage::diagonal (unreferenced vertices are ignored).
  const double diagonal = w.cageTriangles.empty() ? 1.0 : referencedBounds(cage, w.cageTriangles).diagonal();
  std::vector<Vec3> normals;
  normals.reserve(w.cageTriangles.size());
  for (const Triangle& t : w.cageTriangles) normals.push_back(triangleNormal(cage[t[0]], cage[t[1]], cage[t[2]]));
  c.minWeight = HUGE_VAL;
  c.maxWeight = -HUGE_VAL;
  const SparseRows& vw = w.vertexWeights;
  const SparseRows& fw = w.faceWeights;
  for (std::size_t p = 0; p < w.model.points.size(); ++p) {
    double sum = 0.0;
    Vec3 x;
    for (auto k = vw.offsets[p]; k < vw.offsets[p + 1]; ++k) {
      const double v = vw.values[k];
      if (!std::isfinite(v)) ++c.nonFinite;
      sum += v;
      x += v * cage[vw.columns[k]];
      c.minWeight = std::min(c.minWeight, v);
      c.maxWeight = std::max(c.maxWeight, v);
    }
    for (auto k = fw.offsets[p]; k < fw.offsets[p + 1]; ++k) {
      if (!std::isfinite(fw.values[k])) ++c.nonFinite;
      x += fw.values[k] * normals[fw.columns[k]];
    }
    const double unity = std::abs(sum - 1.0);
    const double linear = norm(x - w.model.points[p]) / diagonal;
    if (!(unity <= c.maxUnityError)) {
      c.maxUnityError = unity;
      c.worstUnityPoint = p;
    }
    if (!(linear <= c.maxLinearError)) {
      c.maxLinearError = linear;
      c.worstLinearPoint = p;
    }
    if (!(w.pointFlags[p] & kPointExtended) && !(linear <= c.maxLinearErrorUnextended)) {
      c.maxLinearErrorUnextended = linear;
      c.worstLinearUnextendedPoint = p;
    }
    if (w.pointFlags[p] & kPointExtended) ++c.flaggedOutside;
    if (w.pointFlags[p] & kPointNearSurface) ++c.flaggedNearSurface;
  }
  if (w.model.points.empty()) c.minWeight = c.maxWeight = 0.0;
  return c;
}

}  // namespace cagebake
