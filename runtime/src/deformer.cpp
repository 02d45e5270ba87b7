#include "cagebake/runtime/deformer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace cagebake {

Deformer::Deformer(const BoundWeights& weights) : weights_(weights) {}

std::vector<Vec3> Deformer::scaledPosedNormals(const std::vector<Vec3>& posed) const {
  const auto& rest = weights_.cageVertices;
  std::vector<Vec3> out(weights_.cageTriangles.size());
  for (std::size_t t = 0; t < out.size(); ++t) {
    const Triangle& tri = weights_.cageTriangles[t];
    const Vec3 u1 = rest[tri[1]] - rest[tri[0]], u2 = rest[tri[2]] - rest[tri[0]];
    const Vec3 p1 = posed[tri[1]] - posed[tri[0]], p2 = posed[tri[2]] - posed[tri[0]];
    const Vec3 posedCross = cross(p1, p2);
    const double restArea = 0.5 * norm(cross(u1, u2));
    const double radicand = dot(p1, p1) * dot(u2, u2) - 2.0 * dot(p1, p2) * dot(u1, u2) + dot(u1, u1) * dot(p2, p2);
    const double s = std::sqrt(std::max(radicand, 0.0)) / (std::sqrt(8.0) * restArea);
    out[t] = s * normalized(posedCross);
  }
  return out;
}

void Deformer::deform(const std::vector<Vec3>& posed, std::vector<Vec3>& out) const {
  const auto& model = weights_.model.points;
  const SparseRows& w = weights_.vertexWeights;
  out.resize(model.size());
  if (weights_.method == WeightMethod::Green) {
    const std::vector<Vec3> faceTerms = scaledPosedNormals(posed);
    const SparseRows& psi = weights_.faceWeights;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, model.size(), 1024), [&](const auto& r) {
      for (std::size_t p = r.begin(); p != r.end(); ++p) {
        Vec3 x;
        for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) x += w.values[k] * posed[w.columns[k]];
        for (auto k = psi.offsets[p]; k < psi.offsets[p + 1]; ++k) x += psi.values[k] * faceTerms[psi.columns[k]];
        out[p] = x;
      }
    });
    return;
  }
  std::vector<Vec3> displacement(posed.size());
  for (std::size_t i = 0; i < posed.size(); ++i) displacement[i] = posed[i] - weights_.cageVertices[i];
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, model.size(), 1024), [&](const auto& r) {
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      Vec3 x = model[p];
      for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) x += w.values[k] * displacement[w.columns[k]];
      out[p] = x;
    }
  });
}

}  // namespace cagebake
