#include "cagebake/bake/green.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cagebake/grids/triangle_geometry.h"
#include "green_integrals.h"

namespace cagebake {

GreenCoordinates::Workspace::Workspace(const Cage& cage)
    : relative(cage.vertexCount()), edgeIntegral(cage.edges.size()), edgeNormal(cage.edges.size()) {}

GreenCoordinates::GreenCoordinates(const Cage& cage)
    : cage_(cage),
      planeTolerance_(kPlaneTolerance * cage.diagonal),
      nearSurface_(kNearSurface * cage.diagonal),
      referenceDepth_(kReferenceDepth * cage.diagonal) {}

double GreenCoordinates::evaluateIntegrals(const Vec3& x, double* omega, double* psi, Workspace& ws) const {
  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  for (std::size_t j = 0; j < nv; ++j) ws.relative[j] = cage_.vertices[j] - x;
  for (std::size_t e = 0; e < cage_.edges.size(); ++e) {
    const Vec3& a = ws.relative[cage_.edges[e][0]];
    const Vec3& b = ws.relative[cage_.edges[e][1]];
    ws.edgeIntegral[e] = detail::gcEdgeInt(a, b);
    ws.edgeNormal[e] = normalized(cross(b, a));
  }
  std::fill(omega, omega + nv, 0.0);
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& tri = cage_.triangles[t];
    const Vec3& n = cage_.normals[t];
    const Vec3 v[3] = {ws.relative[tri[0]], ws.relative[tri[1]], ws.relative[tri[2]]};
    const double height = dot(v[0], n);  // signed distance from x to the face plane
    const Vec3 p = height * n;           // foot of x on the plane, relative to x
    double signedSum = 0.0;
    for (int l = 0; l < 3; ++l) {
      const Vec3& a = v[l];
      const Vec3& b = v[(l + 1) % 3];
      const double orientation = dot(cross(a - p, b - p), n);
      if (orientation != 0.0) signedSum += (orientation > 0.0 ? 1.0 : -1.0) * detail::gcTriInt(p, a, b);
    }
    const double integral = -std::abs(signedSum);  // I in methods.md
    psi[t] = -integral;
    // In the face's plane (x not on the face: the caller handles that) the double layer
    // of the face vanishes; skip it rather than divide 0 by 0.
    if (std::abs(height) <= planeTolerance_) continue;
    const auto& edges = cage_.triangleEdges[t];
    const auto& signs = cage_.triangleEdgeSigns[t];
    // N_l = normalize(v_{l+1} x v_l): the stored edge normal is (b x a) for edge (a, b).
    Vec3 N[3];
    Vec3 w = integral * n;
    for (int l = 0; l < 3; ++l) {
      N[l] = double(signs[l]) * ws.edgeNormal[edges[l]];
      w += ws.edgeIntegral[edges[l]] * N[l];
    }
    for (int l = 0; l < 3; ++l) {
      const Vec3& Nn = N[(l + 1) % 3];
      const double denominator = dot(Nn, v[l]);
      if (denominator != 0.0) omega[tri[l]] += dot(Nn, w) / denominator;
    }
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < nv; ++j) sum += omega[j];
  return sum;
}

GreenCoordinates::Nearest GreenCoordinates::nearestTriangle(const Vec3& x) const {
  Nearest best;
  best.distance = HUGE_VAL;
  for (std::uint32_t t = 0; t < cage_.triangleCount(); ++t) {
    const Triangle& tri = cage_.triangles[t];
    Vec3 bary;
    const Vec3 c = closestPointOnTriangle(x, cage_.vertices[tri[0]], cage_.vertices[tri[1]], cage_.vertices[tri[2]], bary);
    const double d = norm(c - x);
    if (d < best.distance) best = {t, c, bary, d};
  }
  return best;
}

bool GreenCoordinates::withinNearBand(const Vec3& x) const {
  for (std::uint32_t t = 0; t < cage_.triangleCount(); ++t) {
    const Triangle& tri = cage_.triangles[t];
    const Vec3& a = cage_.vertices[tri[0]];
    if (std::abs(dot(cage_.normals[t], x - a)) > nearSurface_) continue;  // cheap plane filter
    Vec3 bary;
    if (norm(closestPointOnTriangle(x, a, cage_.vertices[tri[1]], cage_.vertices[tri[2]], bary) - x) <= nearSurface_)
      return true;
  }
  return false;
}

Vec3 GreenCoordinates::pseudoNormal(const Nearest& nearest) const {
  // The angle-weighted pseudo-normal of the closest feature points out of the cage
  // (Baerentzen & Aanaes 2005), so the reference point below it is inside.
  const Triangle& tri = cage_.triangles[nearest.triangle];
  const double b[3] = {nearest.bary.x, nearest.bary.y, nearest.bary.z};
  int zeros = 0, nonZero = -1, zero = -1;
  for (int k = 0; k < 3; ++k) {
    if (b[k] <= 0.0) {
      ++zeros;
      zero = k;
    } else {
      nonZero = k;
    }
  }
  if (zeros == 0) return cage_.normals[nearest.triangle];
  if (zeros == 2) return cage_.vertexPseudoNormals[tri[nonZero]];
  // On the edge opposite the zero coordinate: edge (zero + 1, zero + 2) = triangleEdges[(zero + 1) % 3].
  return cage_.edgePseudoNormals[cage_.triangleEdges[nearest.triangle][(zero + 1) % 3]];
}

void GreenCoordinates::addFaceOffset(std::uint32_t t, const Vec3& x, const Vec3* reference, double* omega,
                                     double* psi) const {
  const Triangle& tri = cage_.triangles[t];
  const Vec3 &a = cage_.vertices[tri[0]], &b = cage_.vertices[tri[1]], &c = cage_.vertices[tri[2]];
  const Vec3& n = cage_.normals[t];
  Vec3 alpha = planeBarycentric(x, a, b, c);
  double beta = dot(x - a, n);
  if (reference) {
    alpha -= planeBarycentric(*reference, a, b, c);
    beta -= dot(*reference - a, n);
  }
  omega[tri[0]] += alpha.x;
  omega[tri[1]] += alpha.y;
  omega[tri[2]] += alpha.z;
  psi[t] += beta;
}

PointKind GreenCoordinates::evaluate(const Vec3& x, double* omega, double* psi, Workspace& ws) const {
  if (withinNearBand(x)) {
    const Nearest nearest = nearestTriangle(x);
    const Vec3 reference = nearest.point - referenceDepth_ * pseudoNormal(nearest);
    evaluateIntegrals(reference, omega, psi, ws);
    addFaceOffset(nearest.triangle, x, &reference, omega, psi);
    return PointKind::NearSurface;
  }
  const double winding = evaluateIntegrals(x, omega, psi, ws);
  if (winding > 0.5) return PointKind::Inside;
  addFaceOffset(nearestTriangle(x).triangle, x, nullptr, omega, psi);
  return PointKind::Outside;
}

GreenCoordinates::Result GreenCoordinates::evaluate(const std::vector<Vec3>& points,
                                                    std::atomic<std::size_t>* progress) const {
  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  Result result;
  result.omega.resize(points.size() * nv);
  result.psi.resize(points.size() * nt);
  result.kinds.resize(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 32), [&](const tbb::blocked_range<std::size_t>& r) {
    Workspace ws(cage_);
    for (std::size_t p = r.begin(); p != r.end(); ++p)
      result.kinds[p] = evaluate(points[p], result.omega.data() + p * nv, result.psi.data() + p * nt, ws);
    if (progress) progress->fetch_add(r.size(), std::memory_order_relaxed);
  });
  return result;
}

}  // namespace cagebake
