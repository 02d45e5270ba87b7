#include "cagebake/bake/mean_value.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cagebake/grids/triangle_geometry.h"

namespace cagebake {

MeanValueCoordinates::Workspace::Workspace(const Cage& cage)
    : unit(cage.vertexCount()), distance(cage.vertexCount()), edgeMean(cage.edges.size()),
      edgeNormal(cage.edges.size()) {}

MeanValueCoordinates::MeanValueCoordinates(const Cage& cage)
    : cage_(cage), surfaceTolerance_(kSurfaceTolerance * cage.diagonal) {}

bool MeanValueCoordinates::evaluateOnSurface(const Vec3& x, double* lambda, const Workspace& ws) const {
  const std::size_t nv = cage_.vertexCount();
  for (std::size_t j = 0; j < nv; ++j)
    if (ws.distance[j] <= surfaceTolerance_) {
      std::fill(lambda, lambda + nv, 0.0);
      lambda[j] = 1.0;
      return true;
    }
  for (std::size_t t = 0; t < cage_.triangleCount(); ++t) {
    const Triangle& tri = cage_.triangles[t];
    const Vec3& a = cage_.vertices[tri[0]];
    if (std::abs(dot(cage_.normals[t], x - a)) > surfaceTolerance_) continue;
    Vec3 bary;
    const Vec3 c = closestPointOnTriangle(x, a, cage_.vertices[tri[1]], cage_.vertices[tri[2]], bary);
    if (norm(c - x) > surfaceTolerance_) continue;
    std::fill(lambda, lambda + nv, 0.0);
    lambda[tri[0]] = bary.x;
    lambda[tri[1]] = bary.y;
    lambda[tri[2]] = bary.z;
    return true;
  }
  return false;
}

void MeanValueCoordinates::evaluate(const Vec3& x, double* lambda, Workspace& ws) const {
  const std::size_t nv = cage_.vertexCount();
  const std::vector<Vec3>& v = cage_.vertices;
  for (std::size_t j = 0; j < nv; ++j) {
    const Vec3 r = v[j] - x;
    const double d = norm(r);
    ws.distance[j] = d;
    ws.unit[j] = d > 0.0 ? (1.0 / d) * r : Vec3{};
  }
  if (evaluateOnSurface(x, lambda, ws)) return;

  // Per edge: half the spherical arc length times the unit normal of the arc's plane.
  // theta/2 = atan2(|a - b|, |a + b|) is accurate over [0, pi].
  for (std::size_t e = 0; e < cage_.edges.size(); ++e) {
    const Vec3& a = ws.unit[cage_.edges[e][0]];
    const Vec3& b = ws.unit[cage_.edges[e][1]];
    const double halfAngle = std::atan2(norm(a - b), norm(a + b));
    const Vec3 n = normalized(cross(a, b));
    ws.edgeNormal[e] = n;
    ws.edgeMean[e] = halfAngle * n;
  }

  std::fill(lambda, lambda + nv, 0.0);
  for (std::size_t t = 0; t < cage_.triangleCount(); ++t) {
    // A triangle whose plane contains x (but not x itself, handled above) subtends no solid
    // angle and contributes nothing.
    const Triangle& tri = cage_.triangles[t];
    if (std::abs(dot(cage_.normals[t], x - v[tri[0]])) <= surfaceTolerance_) continue;
    const auto& edges = cage_.triangleEdges[t];
    const auto& signs = cage_.triangleEdgeSigns[t];
    // Mean vector of the spherical triangle: sum over its arcs, oriented with the face.
    const Vec3 m = double(signs[0]) * ws.edgeMean[edges[0]] + double(signs[1]) * ws.edgeMean[edges[1]] +
                   double(signs[2]) * ws.edgeMean[edges[2]];
    // Corner k is opposite edge (k+1, k+2), which is triangleEdges[t][(k+1) % 3]. Cramer's
    // rule with that edge's normal: w_k = (n . m) / (n . u_k); the sign of n cancels.
    for (int k = 0; k < 3; ++k) {
      const Vec3& n = ws.edgeNormal[edges[(k + 1) % 3]];
      const std::uint32_t i = tri[k];
      const double denominator = dot(n, ws.unit[i]);
      if (denominator != 0.0) lambda[i] += dot(n, m) / (denominator * ws.distance[i]);
    }
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < nv; ++j) sum += lambda[j];
  const double inv = 1.0 / sum;
  for (std::size_t j = 0; j < nv; ++j) lambda[j] *= inv;
}

std::vector<double> MeanValueCoordinates::evaluate(const std::vector<Vec3>& points,
                                                   std::atomic<std::size_t>* progress) const {
  const std::size_t nv = cage_.vertexCount();
  std::vector<double> out(points.size() * nv);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    Workspace ws(cage_);
    for (std::size_t p = r.begin(); p != r.end(); ++p) evaluate(points[p], out.data() + p * nv, ws);
    if (progress) progress->fetch_add(r.size(), std::memory_order_relaxed);
  });
  return out;
}

}  // namespace cagebake
