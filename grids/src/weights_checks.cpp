#include "cagebake/grids/weights_checks.h"

#include <algorithm>
#include <cmath>

namespace cagebake {

WeightChecks checkWeights(const BoundWeights& w) {
  WeightChecks c;
  const auto& cage = w.cageVertices;
  // The diagonal of the referenced vertices, as Cage::diagonal (unreferenced ones are ignored).
  Vec3 lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const Triangle& t : w.cageTriangles)
    for (std::uint32_t v : t) {
      const Vec3& p = cage[v];
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
  const double diagonal = w.cageTriangles.empty() ? 1.0 : norm(hi - lo);
  std::vector<Vec3> normals(w.cageTriangles.size());
  for (std::size_t t = 0; t < normals.size(); ++t) {
    const Triangle& tri = w.cageTriangles[t];
    normals[t] = normalized(cross(cage[tri[1]] - cage[tri[0]], cage[tri[2]] - cage[tri[0]]));
  }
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
    if (w.pointFlags[p] & kPointExtended) ++c.flaggedOutside;
    if (w.pointFlags[p] & kPointNearSurface) ++c.flaggedNearSurface;
  }
  if (w.model.points.empty()) c.minWeight = c.maxWeight = 0.0;
  return c;
}

}  // namespace cagebake
