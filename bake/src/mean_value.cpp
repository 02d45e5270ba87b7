#include "cagebake/bake/mean_value.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cagebake/grids/huge_pages.h"
#include "cage_surface_snap.h"

namespace cagebake {

MeanValueCoordinates::Workspace::Workspace(const Cage& cage)
    : unit(cage.vertexCount()), distance(cage.vertexCount()), inverseDistance(cage.vertexCount()),
      edgeMean(cage.edges.size()),
      edgeCross(cage.edges.size()), height(cage.triangleCount()) {}

MeanValueCoordinates::MeanValueCoordinates(const Cage& cage)
    : cage_(cage), surfaceTolerance_(kSurfaceTolerance * cage.diagonal) {
  referenced_.assign(cage.vertexCount(), 1);
  for (std::uint32_t v : cage.unreferencedVertices) referenced_[v] = 0;
  planeOffset_.reserve(cage.triangleCount());
  for (std::size_t t = 0; t < cage.triangleCount(); ++t)
    planeOffset_.push_back(dot(cage.normals[t], cage.vertices[cage.triangles[t][0]]));
}

bool MeanValueCoordinates::evaluateOnSurface(const Vec3& x, double* lambda, Workspace& ws) const {
  for (std::size_t t = 0; t < cage_.triangleCount(); ++t) ws.height[t] = planeOffset_[t] - dot(cage_.normals[t], x);
  return detail::snapToCageSurface(cage_, x, ws.distance.data(), ws.height.data(), referenced_.data(), surfaceTolerance_,
                                   lambda);
}

void MeanValueCoordinates::evaluate(const Vec3& x, double* lambda, Workspace& ws) const {
  const std::size_t nv = cage_.vertexCount();
  const std::vector<Vec3>& v = cage_.vertices;
  for (std::size_t j = 0; j < nv; ++j) {
    const Vec3 r = v[j] - x;
    const double d = norm(r);
    const double inverse = d > 0.0 ? 1.0 / d : 0.0;
    ws.distance[j] = d;
    ws.inverseDistance[j] = inverse;
    ws.unit[j] = inverse * r;
  }
  if (evaluateOnSurface(x, lambda, ws)) return;

  // Per edge: half the spherical arc length times the unit normal of the arc's plane.
  // theta = atan2(|a x b|, a . b) is accurate over [0, pi].
  for (std::size_t e = 0; e < cage_.edges.size(); ++e) {
    const Vec3& a = ws.unit[cage_.edges[e][0]];
    const Vec3& b = ws.unit[cage_.edges[e][1]];
    const Vec3 c = cross(a, b);
    const double sine = norm(c);
    ws.edgeCross[e] = c;
    ws.edgeMean[e] = sine > 0.0 ? (0.5 * std::atan2(sine, dot(a, b)) / sine) * c : Vec3{};
  }

  std::fill(lambda, lambda + nv, 0.0);
  for (std::size_t t = 0; t < cage_.triangleCount(); ++t) {
    // A triangle whose plane contains x (but not x itself, handled above) subtends no solid
    // angle and contributes nothing.
    const Triangle& tri = cage_.triangles[t];
    if (std::abs(ws.height[t]) <= surfaceTolerance_) continue;
    const auto& edges = cage_.triangleEdges[t];
    const auto& signs = cage_.triangleEdgeSigns[t];
    // Mean vector of the spherical triangle: sum over its arcs, oriented with the face.
    const Vec3 m = double(signs[0]) * ws.edgeMean[edges[0]] + double(signs[1]) * ws.edgeMean[edges[1]] +
                   double(signs[2]) * ws.edgeMean[edges[2]];
    // Split m over the corners, m = sum_k w_k u_k, by Cramer's rule: corner k is opposite
    // edge (k+1, k+2) = triangleEdges[t][(k+1) % 3] and w_k = (m . u_{k+1} x u_{k+2}) / D
    // with D = det(u_0, u_1, u_2). All three corners share one D, computed from the face
    // height (det(v_0 - x, v_1 - x, v_2 - x) = 2 area h): near the face plane D is small and
    // inexact, and a shared D only rescales the face's weights together, which keeps linear
    // precision, where three separately rounded determinants would not.
    // One division per face: 1/D = d0 d1 d2 / (2 area h).
    const double inverseD =
        ws.distance[tri[0]] * ws.distance[tri[1]] * ws.distance[tri[2]] / (2.0 * cage_.areas[t] * ws.height[t]);
    for (int k = 0; k < 3; ++k) {
      const int opposite = (k + 1) % 3;
      const double w = double(signs[opposite]) * dot(ws.edgeCross[edges[opposite]], m) * inverseD;
      lambda[tri[k]] += w * ws.inverseDistance[tri[k]];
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
  std::vector<double> out;  // on huge pages: 26k points x 118 vertices is 6,000 fresh 4 KiB pages
  detail::assignOnHugePages(out, points.size() * nv, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    Workspace ws(cage_);
    for (std::size_t p = r.begin(); p != r.end(); ++p) evaluate(points[p], out.data() + p * nv, ws);
    if (progress) progress->fetch_add(r.size(), std::memory_order_relaxed);
  });
  return out;
}

}  // namespace cagebake
