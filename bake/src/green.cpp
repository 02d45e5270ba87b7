#include "cagebake/bake/green.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cagebake/grids/huge_pages.h"
#include "cagebake/grids/triangle_geometry.h"

namespace cagebake {

GreenCoordinates::Workspace::Workspace(const Cage& cage)
    : relative(cage.vertexCount()), distance(cage.vertexCount()), linePotential(cage.edges.size()) {}

GreenCoordinates::GreenCoordinates(const Cage& cage)
    : cage_(cage) {
  const std::size_t nt = cage.triangleCount();
  hatGradient_.resize(3 * nt);
  edgeOutward_.resize(3 * nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& tri = cage.triangles[t];
    const Vec3& n = cage.normals[t];
    for (int k = 0; k < 3; ++k) {
      const Vec3& a = cage.vertices[tri[(k + 1) % 3]];
      const Vec3& b = cage.vertices[tri[(k + 2) % 3]];
      // grad phi_k = n x (opposite edge) / (2 area): points from that edge towards corner k.
      hatGradient_[3 * t + k] = (1.0 / (2.0 * cage.areas[t])) * cross(n, b - a);
      const Vec3 edge = cage.vertices[tri[(k + 1) % 3]] - cage.vertices[tri[k]];
      edgeOutward_[3 * t + k] = normalized(cross(edge, n));
    }
  }
  edgeDirection_.reserve(cage.edges.size());
  for (const Edge& e : cage.edges) edgeDirection_.push_back(normalized(cage.vertices[e[1]] - cage.vertices[e[0]]));
}

namespace {

// Integral of 1/|p - x| over the segment from x + ra to x + rb (unit direction s), in the
// form that never subtracts nearly equal numbers: (R + s.r) for endpoints ahead of the
// foot of x on the line, rho^2 / (R - s.r) for those behind it.
inline double linePotential(const Vec3& s, const Vec3& ra, double Ra, const Vec3& rb, double Rb) {
  const double sa = dot(s, ra), sb = dot(s, rb);  // sb > sa
  if (sa >= 0.0) return std::log((Rb + sb) / (Ra + sa));
  if (sb <= 0.0) return std::log((Ra - sa) / (Rb - sb));
  const double rho2 = squaredNorm(cross(s, ra));
  return std::log((Rb + sb) * (Ra - sa) / rho2);
}

constexpr double kInvFourPi = 0.07957747154594766788;  // 1 / (4 pi)

}  // namespace

double GreenCoordinates::evaluateIntegrals(const Vec3& x, double* omega, double* psi, Workspace& ws) const {
  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  for (std::size_t j = 0; j < nv; ++j) {
    ws.relative[j] = cage_.vertices[j] - x;
    ws.distance[j] = norm(ws.relative[j]);
  }
  for (std::size_t e = 0; e < cage_.edges.size(); ++e) {
    const std::uint32_t a = cage_.edges[e][0], b = cage_.edges[e][1];
    ws.linePotential[e] =
        linePotential(edgeDirection_[e], ws.relative[a], ws.distance[a], ws.relative[b], ws.distance[b]);
  }
  std::fill(omega, omega + nv, 0.0);
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& tri = cage_.triangles[t];
    const Vec3& r0 = ws.relative[tri[0]];
    const Vec3& r1 = ws.relative[tri[1]];
    const Vec3& r2 = ws.relative[tri[2]];
    const double R0 = ws.distance[tri[0]], R1 = ws.distance[tri[1]], R2 = ws.distance[tri[2]];
    const double height = dot(cage_.normals[t], r0);  // > 0 when x is on the inner side
    // Signed solid angle (Van Oosterom & Strackee 1983); det(r0, r1, r2) = 2 area * height.
    const double denominator = R0 * R1 * R2 + dot(r0, r1) * R2 + dot(r1, r2) * R0 + dot(r2, r0) * R1;
    const double solidAngle = 2.0 * std::atan2(2.0 * cage_.areas[t] * height, denominator);
    const Vec3* m = &edgeOutward_[3 * t];
    const std::uint32_t* edges = cage_.triangleEdges[t].data();
    const double L0 = ws.linePotential[edges[0]], L1 = ws.linePotential[edges[1]], L2 = ws.linePotential[edges[2]];
    const Vec3 edgeSum = L0 * m[0] + L1 * m[1] + L2 * m[2];
    psi[t] = (dot(m[0], r0) * L0 + dot(m[1], r1) * L1 + dot(m[2], r2) * L2 - height * solidAngle) * kInvFourPi;
    const Vec3* g = &hatGradient_[3 * t];
    // phi_k at the foot of x: phi_k vanishes at corner k + 1, so phi_k(x) = g_k . (x - v_{k+1}).
    omega[tri[0]] += (-dot(g[0], r1) * solidAngle - height * dot(g[0], edgeSum)) * kInvFourPi;
    omega[tri[1]] += (-dot(g[1], r2) * solidAngle - height * dot(g[1], edgeSum)) * kInvFourPi;
    omega[tri[2]] += (-dot(g[2], r0) * solidAngle - height * dot(g[2], edgeSum)) * kInvFourPi;
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < nv; ++j) sum += omega[j];
  return sum;
}

GreenCoordinates::Nearest GreenCoordinates::nearestTriangle(const Vec3& x, double within) const {
  Nearest best;
  best.distance = HUGE_VAL;
  for (std::uint32_t t = 0; t < cage_.triangleCount(); ++t) {
    const Triangle& tri = cage_.triangles[t];
    const Vec3& a = cage_.vertices[tri[0]];
    if (std::abs(dot(cage_.normals[t], x - a)) > std::min(within, best.distance)) continue;  // plane filter
    Vec3 bary;
    const Vec3 c = closestPointOnTriangle(x, a, cage_.vertices[tri[1]], cage_.vertices[tri[2]], bary);
    const double d = norm(c - x);
    if (d < best.distance) best = {t, c, bary, d};
  }
  return best;
}

GreenCoordinates::NearestEdge GreenCoordinates::nearestEdge(const Vec3& x) const {
  NearestEdge best;
  best.distance = HUGE_VAL;
  for (std::uint32_t e = 0; e < cage_.edges.size(); ++e) {
    const Vec3& a = cage_.vertices[cage_.edges[e][0]];
    const Vec3 d = cage_.vertices[cage_.edges[e][1]] - a;
    const double s = std::clamp(dot(x - a, d) / dot(d, d), 0.0, 1.0);
    const Vec3 q = a + s * d;
    const double distance = norm(x - q);
    if (distance < best.distance) best = {e, q, s, distance};
  }
  return best;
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

PointKind GreenCoordinates::evaluateDirect(const Vec3& x, double* omega, double* psi, Workspace& ws) const {
  if (evaluateIntegrals(x, omega, psi, ws) > 0.5) return PointKind::Inside;
  addFaceOffset(nearestTriangle(x, HUGE_VAL).triangle, x, nullptr, omega, psi);
  return PointKind::Outside;
}

double GreenCoordinates::reproductionError(const Vec3& x, const double* omega, const double* psi) const {
  double sum = 0.0;
  Vec3 r;
  for (std::size_t j = 0; j < cage_.vertexCount(); ++j) {
    sum += omega[j];
    r += omega[j] * cage_.vertices[j];
  }
  for (std::size_t t = 0; t < cage_.triangleCount(); ++t) r += psi[t] * cage_.normals[t];
  return std::max(std::abs(sum - 1.0), norm(r - x) / cage_.diagonal);
}

bool GreenCoordinates::evaluateFromReference(const Vec3& x, std::uint32_t face, const Vec3& foot,
                                             const Vec3* directions, int count, double depth, double* omega,
                                             double* psi, Workspace& ws) const {
  // The first candidate direction whose reference point is inside (winding ~1) wins. Its
  // depth grows (x4, up to 64x) while the reference point's own coordinates miss partition
  // of unity or reproduction by more than kReferenceQuality: around slivers and thin
  // features the integrals need more room than around well-shaped faces.
  for (int k = 0; k < count; ++k) {
    if (evaluateIntegrals(foot - depth * directions[k], omega, psi, ws) <= 0.5) continue;
    double chosen = depth;
    for (double d = depth; d <= 64.0 * depth; d *= 4.0) {
      const Vec3 reference = foot - d * directions[k];
      if (evaluateIntegrals(reference, omega, psi, ws) <= 0.5) break;  // went through the cage
      chosen = d;
      if (reproductionError(reference, omega, psi) <= kReferenceQuality) break;
    }
    const Vec3 reference = foot - chosen * directions[k];
    evaluateIntegrals(reference, omega, psi, ws);
    addFaceOffset(face, x, &reference, omega, psi);
    return true;
  }
  return false;
}

PointKind GreenCoordinates::evaluate(const Vec3& x, double* omega, double* psi, Workspace& ws) const {
  const double diagonal = cage_.diagonal;
  const Nearest face = nearestTriangle(x, 2.0 * kEdgeBand * diagonal);
  if (face.distance > 2.0 * kEdgeBand * diagonal) return evaluateDirect(x, omega, psi, ws);

  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  const NearestEdge edge = nearestEdge(x);
  if (edge.distance < 2.0 * kEdgeBand * diagonal) {
    // Close to an edge or vertex: blend, with a smooth weight, from the direct integrals
    // (accurate beyond kEdgeBand) to a reference point kEdgeDepth inside along the edge's or
    // vertex's pseudo-normal, offset back to x in the nearest face's frame.
    // Within 2 kEdgeDepth of an end the vertex is the feature: a reference point along the
    // edge's pseudo-normal would lie in the plane of the vertex's other faces.
    const Edge& e = cage_.edges[edge.edge];
    const double length = norm(cage_.vertices[e[1]] - cage_.vertices[e[0]]);
    const double nearEnd = 2.0 * kEdgeDepth * diagonal / length;
    Vec3 foot = edge.point, feature = cage_.edgePseudoNormals[edge.edge];
    if (edge.along <= nearEnd || edge.along >= 1.0 - nearEnd) {
      const std::uint32_t v = edge.along <= 0.5 ? e[0] : e[1];
      foot = cage_.vertices[v];
      feature = cage_.vertexPseudoNormals[v];
    }
    const Triangle& tri = cage_.triangles[face.triangle];
    const Vec3 candidates[] = {feature, cage_.normals[face.triangle], cage_.vertexPseudoNormals[tri[0]],
                               cage_.vertexPseudoNormals[tri[1]], cage_.vertexPseudoNormals[tri[2]]};
    const bool outside = dot(x - foot, feature) > 0.0 && face.distance > kFaceBand * diagonal;
    if (!evaluateFromReference(x, face.triangle, foot, candidates, 5, kEdgeDepth * diagonal, omega, psi, ws))
      return evaluateDirect(x, omega, psi, ws);
    const double t = std::clamp(edge.distance / (kEdgeBand * diagonal) - 1.0, 0.0, 1.0);
    const double direct = t * t * (3.0 - 2.0 * t);  // smoothstep: 0 inside kEdgeBand, 1 at twice it
    if (direct > 0.0) {
      ws.blendOmega.resize(nv);
      ws.blendPsi.resize(nt);
      evaluateDirect(x, ws.blendOmega.data(), ws.blendPsi.data(), ws);
      for (std::size_t j = 0; j < nv; ++j) omega[j] += direct * (ws.blendOmega[j] - omega[j]);
      for (std::size_t j = 0; j < nt; ++j) psi[j] += direct * (ws.blendPsi[j] - psi[j]);
    }
    if (outside) return PointKind::Outside;
    return face.distance <= kFaceBand * diagonal ? PointKind::NearSurface : PointKind::Inside;
  }
  if (face.distance <= kFaceBand * diagonal) {
    // On a face, away from its edges: the integrals are accurate down to ~1e-9 of the
    // diagonal there, so a reference point just below the face suffices.
    const Vec3 normal = cage_.normals[face.triangle];
    if (evaluateFromReference(x, face.triangle, face.point, &normal, 1, kFaceDepth * diagonal, omega, psi, ws))
      return PointKind::NearSurface;
  }
  return evaluateDirect(x, omega, psi, ws);
}

GreenCoordinates::Result GreenCoordinates::evaluate(const std::vector<Vec3>& points,
                                                    std::atomic<std::size_t>* progress) const {
  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  Result result;
  detail::assignOnHugePages(result.omega, points.size() * nv, 0.0);  // fresh 4 KiB pages cost a fault each
  detail::assignOnHugePages(result.psi, points.size() * nt, 0.0);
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
