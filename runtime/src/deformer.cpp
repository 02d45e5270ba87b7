#include "cagebake/runtime/deformer.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cagebake {
namespace {

void checkRows(const BoundWeights& w) {
  const std::size_t points = w.model.points.size();
  if (w.vertexWeights.rows() != points || (w.method == WeightMethod::Green && w.faceWeights.rows() != points))
    throw std::invalid_argument(fmt::format("Deformer: {} weight rows for {} model points", w.vertexWeights.rows(), points));
}

void checkPosed(std::size_t posed, std::size_t rest) {
  if (posed != rest)
    throw std::invalid_argument(fmt::format("posed cage has {} vertices, the rest cage has {}", posed, rest));
}

}  // namespace

std::vector<Vec3> scaledPosedNormals(const std::vector<Vec3>& rest, const std::vector<Triangle>& triangles,
                                     const std::vector<Vec3>& posed) {
  checkPosed(posed.size(), rest.size());
  std::vector<Vec3> out(triangles.size());
  for (std::size_t t = 0; t < out.size(); ++t) {
    const Triangle& tri = triangles[t];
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

void deformModel(const BoundWeights& weights, const std::vector<Vec3>& posed, std::vector<Vec3>& out) {
  checkRows(weights);
  checkPosed(posed.size(), weights.cageVertices.size());
  const auto& model = weights.model.points;
  const SparseRows& w = weights.vertexWeights;
  out.resize(model.size());
  if (weights.method == WeightMethod::Green) {
    const std::vector<Vec3> faceTerms = scaledPosedNormals(weights.cageVertices, weights.cageTriangles, posed);
    const SparseRows& psi = weights.faceWeights;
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
  for (std::size_t i = 0; i < posed.size(); ++i) displacement[i] = posed[i] - weights.cageVertices[i];
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, model.size(), 1024), [&](const auto& r) {
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      Vec3 x = model[p];
      for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) x += w.values[k] * displacement[w.columns[k]];
      out[p] = x;
    }
  });
}

Deformer::Deformer(BoundWeights weights) : weights_(std::make_shared<const BoundWeights>(std::move(weights))) {
  checkRows(*weights_);
}

Deformer::Deformer(std::shared_ptr<const BoundWeights> weights) : weights_(std::move(weights)) {
  if (!weights_) throw std::invalid_argument("Deformer: no weights");
  checkRows(*weights_);
}

void Deformer::deform(const std::vector<Vec3>& posed, std::vector<Vec3>& out) const { deformModel(*weights_, posed, out); }

std::vector<Vec3> Deformer::scaledPosedNormals(const std::vector<Vec3>& posed) const {
  return cagebake::scaledPosedNormals(weights_->cageVertices, weights_->cageTriangles, posed);
}

}  // namespace cagebake
