// Positive mean value coordinates (positive_mean_value.h): set-up, the per-point frame (surface,
// side, contour), and the batch over points. The visible part of each face: pmvc_visible_part.cpp.
#include "cagebake/bake/positive_mean_value.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "cage_occlusion.h"
#include "cagebake/grids/huge_pages.h"
#include "cage_surface_snap.h"
#include "pmvc_point.h"

namespace cagebake {
namespace {
constexpr double kPi = 3.14159265358979323846;
// Occlusion rays ignore hits this close (x diagonal) to either end: the single-precision
// rounding of the cage in Embree (~6e-8 of the half diagonal) stays well inside it.
constexpr double kRayMargin = 1e-6;
}  // namespace

PositiveMeanValueCoordinates::Workspace::Workspace(const Cage& cage)
    : unit(cage.vertexCount()), distance(cage.vertexCount()), height(cage.triangleCount()),
      candidate(cage.triangleCount()) {
  contour.reserve(cage.edges.size());
  arcNormal.reserve(cage.edges.size());
  for (std::vector<double>* v : {&arcX, &arcY, &arcZ, &arcCos, &arcSin, &fromX, &fromY, &fromZ, &alongX, &alongY, &alongZ})
    v->reserve(cage.edges.size());
  arcMask.resize(cage.edges.size());
  // The top level's list plus one filtered list per subdivision level (at most 16 deep).
  arcStack.reserve(cage.edges.size() * 18);
  arcKind.reserve(cage.edges.size() * 18);
}

PositiveMeanValueCoordinates::PositiveMeanValueCoordinates(const Cage& cage, std::uint32_t samples)
    : cage_(cage), samples_(samples), surfaceTolerance_(kSurfaceTolerance * cage.diagonal) {
  if (samples < kMinSamples || samples > kMaxSamples)
    throw std::invalid_argument("positive mean value samples must be in [" + std::to_string(kMinSamples) + ", " +
                                std::to_string(kMaxSamples) + "], got " + std::to_string(samples));
  leafSolidAngle_ = 4.0 * kPi / double(samples);
  referenced_.assign(cage.vertexCount(), 1);
  for (std::uint32_t v : cage.unreferencedVertices) referenced_[v] = 0;
  planeOffset_.reserve(cage.triangleCount());
  for (std::size_t t = 0; t < cage.triangleCount(); ++t)
    planeOffset_.push_back(dot(cage.normals[t], cage.vertices[cage.triangles[t][0]]));
  // A closed 2-manifold: every edge has exactly two faces.
  edgeFaces_.assign(cage.edges.size(), {0u, 0u});
  std::vector<std::uint8_t> seen(cage.edges.size(), 0);
  for (std::uint32_t t = 0; t < cage.triangleCount(); ++t)
    for (std::uint32_t e : cage.triangleEdges[t]) edgeFaces_[e][seen[e]++ ? 1 : 0] = t;
  const std::size_t ne = cage.edges.size();
  edgeBeyond_.assign(cage.triangleCount() * ne, 0);
  for (std::size_t t = 0; t < cage.triangleCount(); ++t)
    for (std::size_t e = 0; e < ne; ++e) {
      const double a = dot(cage.normals[t], cage.vertices[cage.edges[e][0]]) - planeOffset_[t];
      const double b = dot(cage.normals[t], cage.vertices[cage.edges[e][1]]) - planeOffset_[t];
      edgeBeyond_[t * ne + e] = std::uint8_t((a >= -surfaceTolerance_ && b >= -surfaceTolerance_ ? 1 : 0) |
                                             (a <= surfaceTolerance_ && b <= surfaceTolerance_ ? 2 : 0));
    }
  const std::size_t nt = cage.triangleCount();
  faceSide_.assign(nt * nt, 0);
  for (std::size_t f = 0; f < nt; ++f)
    for (std::size_t t = 0; t < nt; ++t) {
      bool below = true, above = true;
      for (std::uint32_t v : cage.triangles[t]) {
        const double s = dot(cage.normals[f], cage.vertices[v]) - planeOffset_[f];
        below = below && s <= surfaceTolerance_;
        above = above && s >= -surfaceTolerance_;
      }
      faceSide_[f * nt + t] = std::uint8_t((below ? 1 : 0) | (above ? 2 : 0));
    }
  occlusion_ = std::make_unique<detail::CageOcclusion>(cage_, kRayMargin * cage.diagonal);
}

PositiveMeanValueCoordinates::~PositiveMeanValueCoordinates() = default;

bool PositiveMeanValueCoordinates::evaluateOnSurface(const Vec3& x, double* lambda, Workspace& ws) const {
  return detail::snapToCageSurface(cage_, x, ws.distance.data(), ws.height.data(), referenced_.data(), surfaceTolerance_,
                                   lambda);
}

void PositiveMeanValueCoordinates::evaluate(const Vec3& x, double* lambda, Workspace& ws, PointReport* report) const {
  const std::size_t nv = cage_.vertexCount(), nt = cage_.triangleCount();
  for (std::size_t j = 0; j < nv; ++j) {
    const Vec3 r = cage_.vertices[j] - x;
    const double d = norm(r);
    ws.distance[j] = d;
    ws.unit[j] = d > 0.0 ? (1.0 / d) * r : Vec3{};
  }
  for (std::size_t t = 0; t < nt; ++t) ws.height[t] = planeOffset_[t] - dot(cage_.normals[t], x);
  if (report) *report = {};
  if (evaluateOnSurface(x, lambda, ws)) return;

  // The side: the winding number (sum of the faces' signed solid angles, 4 pi inside, 0 outside).
  double winding = 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& tri = cage_.triangles[t];
    winding += detail::solidAngle(ws.unit[tri[0]], ws.unit[tri[1]], ws.unit[tri[2]]);
  }
  const bool inside = winding > 2.0 * kPi;
  const double side = inside ? 1.0 : -1.0;
  // The faces x can see from its side, and the contour between them and the rest.
  for (std::size_t t = 0; t < nt; ++t) ws.candidate[t] = side * ws.height[t] > surfaceTolerance_ ? 1 : 0;
  ws.contour.clear();
  ws.arcNormal.clear();
  for (std::vector<double>* v : {&ws.arcX, &ws.arcY, &ws.arcZ, &ws.arcCos, &ws.arcSin, &ws.fromX, &ws.fromY, &ws.fromZ,
                                 &ws.alongX, &ws.alongY, &ws.alongZ})
    v->clear();
  for (std::uint32_t e = 0; e < cage_.edges.size(); ++e)
    if (ws.candidate[edgeFaces_[e][0]] != ws.candidate[edgeFaces_[e][1]]) {
      const Vec3& a = ws.unit[cage_.edges[e][0]];
      const Vec3& b = ws.unit[cage_.edges[e][1]];
      ws.contour.push_back(e);
      ws.arcNormal.push_back(cross(a, b));
      // The cap around the arc's middle through its ends bounds it (for the quick rejection).
      const Vec3 m = a + b;
      const double length = norm(m);
      const Vec3 centre = length > 0.0 ? (1.0 / length) * m : a;
      ws.arcX.push_back(centre.x);
      ws.arcY.push_back(centre.y);
      ws.arcZ.push_back(centre.z);
      ws.arcCos.push_back(length > 0.0 ? dot(centre, a) : -1.0);
      ws.arcSin.push_back(length > 0.0 ? norm(cross(centre, a)) : 0.0);
      const Vec3 from = cage_.vertices[cage_.edges[e][0]] - x;
      const Vec3 along = cage_.vertices[cage_.edges[e][1]] - cage_.vertices[cage_.edges[e][0]];
      ws.fromX.push_back(from.x);
      ws.fromY.push_back(from.y);
      ws.fromZ.push_back(from.z);
      ws.alongX.push_back(along.x);
      ws.alongY.push_back(along.y);
      ws.alongZ.push_back(along.z);
    }
  ws.arcStack.clear();
  ws.arcKind.clear();
  for (std::uint32_t a = 0; a < ws.contour.size(); ++a) {
    ws.arcStack.push_back(a);
    ws.arcKind.push_back(0);
  }
  // Inside with no contour every face is seen whole: mean value coordinates, no rays.
  const bool allVisible = inside && ws.contour.empty();

  std::fill(lambda, lambda + nv, 0.0);
  PmvcPoint point(*this, ws, x, side, allVisible, lambda);
  for (std::uint32_t t = 0; t < nt; ++t)
    if (ws.candidate[t]) point.addFace(t);
  double sum = 0.0;
  for (std::size_t j = 0; j < nv; ++j) sum += lambda[j];
  if (!(sum > 0.0)) {
    // Every point sees some face; should every ray still miss (a cage thinner than the ray
    // margin around x), fall back to all the faces x is below, still >= 0 and normalised.
    std::fill(lambda, lambda + nv, 0.0);
    PmvcPoint all(*this, ws, x, side, true, lambda);
    for (std::uint32_t t = 0; t < nt; ++t)
      if (ws.candidate[t]) all.addFace(t);
    sum = 0.0;
    for (std::size_t j = 0; j < nv; ++j) sum += lambda[j];
  }
  const double inverse = 1.0 / sum;
  for (std::size_t j = 0; j < nv; ++j) lambda[j] *= inverse;
  if (report) {
    report->inside = inside;
    // |W - W_exact|_1 <= ambiguous + spread, and |W/S - W*/S*|_1 <= 2 |W - W*|_1 / S.
    report->errorBound = 2.0 * (point.ambiguous() + point.spread()) * inverse;
    report->rays = point.rays();
    report->leaves = point.leaves();
  }
}

PositiveMeanValueCoordinates::Result PositiveMeanValueCoordinates::evaluate(const std::vector<Vec3>& points,
                                                                            std::atomic<std::size_t>* progress) const {
  const std::size_t nv = cage_.vertexCount(), np = points.size();
  Result result;
  detail::assignOnHugePages(result.lambda, np * nv, 0.0);
  result.inside.assign(np, 1);
  std::vector<double> bound(np, 0.0);
  std::vector<std::uint32_t> rays(np, 0), leaves(np, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, 16), [&](const tbb::blocked_range<std::size_t>& r) {
    Workspace ws(cage_);
    PointReport report;
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      evaluate(points[p], result.lambda.data() + p * nv, ws, &report);
      result.inside[p] = report.inside ? 1 : 0;
      bound[p] = report.errorBound;
      rays[p] = report.rays;
      leaves[p] = report.leaves;
    }
    if (progress) progress->fetch_add(r.size(), std::memory_order_relaxed);
  });
  for (std::size_t p = 0; p < np; ++p) {
    result.maxErrorBound = std::max(result.maxErrorBound, bound[p]);
    result.rays += rays[p];
    result.leaves += leaves[p];
  }
  return result;
}

}  // namespace cagebake
