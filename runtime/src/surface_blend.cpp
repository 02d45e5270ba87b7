// Near-surface weights of a harmonic bake (surface_blend.h).
#include "surface_blend.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cagebake/grids/triangle_geometry.h"

namespace cagebake::detail {
namespace {

constexpr int kTileSide = 4;  // cells per tile edge

double boxDistance2(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double e = std::max({lo[a] - x[a], 0.0, x[a] - hi[a]});
    d2 += e * e;
  }
  return d2;
}

}  // namespace

CageSurfaceIndex::CageSurfaceIndex(const BakeGridLayout& layout, const std::vector<Vec3>& vertices,
                                   const std::vector<Triangle>& triangles)
    : layout_(layout), delta_(kBlendVoxels * layout.voxelSize), triangles_(triangles) {
  const std::size_t T = triangles.size();
  corners_.resize(3 * T);
  boxLo_.resize(T);
  boxHi_.resize(T);
  for (int a = 0; a < 3; ++a) tiles_[a] = layout.dims[std::size_t(a)] / kTileSide + 2;
  for (std::size_t t = 0; t < T; ++t) {
    for (int k = 0; k < 3; ++k) corners_[3 * t + std::size_t(k)] = vertices[triangles[t][std::size_t(k)]];
    const Vec3 &a = corners_[3 * t], &b = corners_[3 * t + 1], &c = corners_[3 * t + 2];
    boxLo_[t] = {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
    boxHi_[t] = {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
  }
  fillTiles(delta_, tileStart_, tileTriangles_);
  fillTiles(kRayReach * delta_, rayStart_, rayTriangles_);
}

// Two passes over the triangles' tile ranges (count, then fill): CSR in increasing triangle
// order per tile. A tile gets a triangle whose box grown by `reach` meets the tile's box and
// whose plane is within `reach` of it.
void CageSurfaceIndex::fillTiles(double reach, std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& list) const {
  const std::size_t T = triangles_.size();
  const std::size_t tileCount = std::size_t(tiles_[0]) * std::size_t(tiles_[1]) * std::size_t(tiles_[2]);
  std::vector<std::uint32_t> count(tileCount + 1, 0);
  const BakeGridLayout& layout = layout_;
  const double tileWorld = kTileSide * layout.voxelSize;
  auto forTiles = [&](std::size_t t, auto&& visit) {
    const Vec3 &a = corners_[3 * t], &b = corners_[3 * t + 1], &c = corners_[3 * t + 2];
    const Vec3 n = triangleNormal(a, b, c);
    std::int32_t lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, std::int32_t(std::floor((boxLo_[t][k] - reach - layout.origin[k]) / tileWorld)));
      hi[k] = std::min(tiles_[k] - 1, std::int32_t(std::floor((boxHi_[t][k] + reach - layout.origin[k]) / tileWorld)));
    }
    const double support = 0.5 * tileWorld * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z));
    for (std::int32_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int32_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int32_t i = lo[0]; i <= hi[0]; ++i) {
          const Vec3 centre = layout.origin + tileWorld * Vec3{i + 0.5, j + 0.5, k + 0.5};
          if (std::fabs(dot(n, centre - a)) > reach + support + 1e-9 * tileWorld) continue;
          visit(std::size_t(i) + std::size_t(tiles_[0]) * (std::size_t(j) + std::size_t(tiles_[1]) * std::size_t(k)));
        }
  };
  for (std::size_t t = 0; t < T; ++t) forTiles(t, [&](std::size_t tile) { ++count[tile + 1]; });
  for (std::size_t k = 0; k < tileCount; ++k) count[k + 1] += count[k];
  start = count;
  list.resize(count[tileCount]);
  for (std::size_t t = 0; t < T; ++t) forTiles(t, [&](std::size_t tile) { list[count[tile]++] = std::uint32_t(t); });
}

std::int64_t CageSurfaceIndex::tileOf(const Vec3& x) const {
  const double tileWorld = kTileSide * layout_.voxelSize;
  std::int64_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((x[a] - layout_.origin[a]) / tileWorld);
    if (!(f >= 0.0 && f < double(tiles_[a]))) return -1;
    c[a] = std::int64_t(f);
  }
  return c[0] + std::int64_t(tiles_[0]) * (c[1] + std::int64_t(tiles_[1]) * c[2]);
}

bool CageSurfaceIndex::closest(const Vec3& x, SurfacePoint& out) const {
  const std::int64_t tile = tileOf(x);
  if (tile < 0) return false;
  double best = delta_ * delta_;
  bool found = false;
  for (std::uint32_t k = tileStart_[std::size_t(tile)]; k < tileStart_[std::size_t(tile) + 1]; ++k) {
    const std::uint32_t t = tileTriangles_[k];
    if (!(boxDistance2(x, boxLo_[t], boxHi_[t]) < best)) continue;
    Vec3 bary;
    const Vec3 p = closestPointOnTriangle(x, corners_[3 * t], corners_[3 * t + 1], corners_[3 * t + 2], bary);
    const double d2 = squaredNorm(x - p);
    if (d2 < best) {  // strict: ties keep the smaller triangle
      best = d2;
      found = true;
      out.point = p;
      out.triangle = t;
      out.bary = bary;
    }
  }
  if (found) out.distance = std::sqrt(best);
  return found;
}

bool CageSurfaceIndex::rayTriangle(std::uint32_t t, const Vec3& x, const Vec3& n, double& tHit, Vec3& baryHit) const {
  // Moeller-Trumbore, with a barycentric slack: a ray through a shared edge hits one of its triangles.
  constexpr double kSlack = 1e-12;
  const Vec3 &a = corners_[3 * t], &b = corners_[3 * t + 1], &c = corners_[3 * t + 2];
  const Vec3 e1 = b - a, e2 = c - a, pv = cross(n, e2);
  const double det = dot(e1, pv);
  if (det == 0.0) return false;
  const double inv = 1.0 / det;
  const Vec3 tv = x - a;
  const double u = dot(tv, pv) * inv;
  if (u < -kSlack || u > 1.0 + kSlack) return false;
  const Vec3 qv = cross(tv, e1);
  const double v = dot(n, qv) * inv;
  if (v < -kSlack || u + v > 1.0 + kSlack) return false;
  tHit = dot(e2, qv) * inv;
  if (!(tHit > 0.0)) return false;
  const double uu = std::clamp(u, 0.0, 1.0), vv = std::clamp(v, 0.0, 1.0 - uu);
  baryHit = {1.0 - uu - vv, uu, vv};
  return true;
}

bool CageSurfaceIndex::firstHit(const Vec3& x, const Vec3& n, double tMax, double& tHit, std::uint32_t& triangle,
                                Vec3& baryHit) const {
  const std::int64_t tile = tileOf(x);
  if (tile < 0) return false;
  bool found = false;
  double best = tMax;
  for (std::uint32_t k = rayStart_[std::size_t(tile)]; k < rayStart_[std::size_t(tile) + 1]; ++k) {
    const std::uint32_t t = rayTriangles_[k];
    double tt = 0.0;
    Vec3 bary;
    if (!rayTriangle(t, x, n, tt, bary) || !(tt <= best)) continue;
    if (found && tt == best) continue;  // ties keep the smaller triangle
    best = tt;
    found = true;
    triangle = t;
    baryHit = bary;
  }
  if (found) tHit = best;
  return found;
}

bool CageSurfaceIndex::firstHitAnywhere(const Vec3& x, const Vec3& n, double& tHit, std::uint32_t& triangle,
                                        Vec3& baryHit) const {
  bool found = false;
  double best = std::numeric_limits<double>::infinity();
  for (std::uint32_t t = 0; t < std::uint32_t(triangles_.size()); ++t) {
    double tt = 0.0;
    Vec3 bary;
    if (!rayTriangle(t, x, n, tt, bary) || !(tt < best)) continue;
    best = tt;
    found = true;
    triangle = t;
    baryHit = bary;
  }
  if (found) tHit = best;
  return found;
}

int CageSurfaceIndex::nearTriangles(const Vec3& x, double radius, SurfacePoint* out, int capacity) const {
  const std::int64_t tile = tileOf(x);
  if (tile < 0) return 0;
  int n = 0;
  const double r2 = radius * radius;
  for (std::uint32_t k = rayStart_[std::size_t(tile)]; k < rayStart_[std::size_t(tile) + 1]; ++k) {
    const std::uint32_t t = rayTriangles_[k];
    if (!(boxDistance2(x, boxLo_[t], boxHi_[t]) <= r2)) continue;
    SurfacePoint sp;
    sp.point = closestPointOnTriangle(x, corners_[3 * t], corners_[3 * t + 1], corners_[3 * t + 2], sp.bary);
    sp.distance = norm(x - sp.point);
    sp.triangle = t;
    if (!(sp.distance <= radius)) continue;
    // Keep the `capacity` nearest (ties: the smaller triangle), in triangle order otherwise.
    if (n < capacity) {
      out[n++] = sp;
      continue;
    }
    int worst = 0;
    for (int j = 1; j < n; ++j)
      if (out[j].distance >= out[worst].distance) worst = j;
    if (sp.distance < out[worst].distance) {
      for (int j = worst; j + 1 < n; ++j) out[j] = out[j + 1];
      out[n - 1] = sp;
    }
  }
  return n;
}

// The valued corners of x's cell and their t_c / (sum of those t_c); `present` gets that sum.
static int trilinearCorners(const BakeSamples& s, const Vec3& x, std::int64_t* rows, double* weights, double& present) {
  present = 0.0;
  const BakeGridLayout& L = s.layout;
  const double u[3] = {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
  std::int32_t base[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    if (!(u[a] > -1.0 && u[a] < double(L.dims[std::size_t(a)]))) return 0;
    const double b = std::floor(u[a]);
    base[a] = std::int32_t(b);
    f[a] = u[a] - b;
  }
  int n = 0;
  for (int c = 0; c < 8; ++c) {
    const double t = ((c & 1) ? f[0] : 1.0 - f[0]) * ((c & 2) ? f[1] : 1.0 - f[1]) * ((c & 4) ? f[2] : 1.0 - f[2]);
    if (!(t > 0.0)) continue;
    const std::int64_t row = s.rowAt(base[0] + (c & 1), base[1] + ((c >> 1) & 1), base[2] + (c >> 2));
    if (row < 0) continue;
    rows[n] = row;
    weights[n++] = t;
    present += t;
  }
  for (int k = 0; k < n; ++k) weights[k] /= present;
  return n;
}

double addTrilinearWeights(const BakeSamples& s, const Vec3& x, double coef, double* acc) {
  std::int64_t rows[8];
  double t[8], present = 0.0;
  const int n = trilinearCorners(s, x, rows, t, present);
  const std::size_t V = s.vertexCount;
  for (int c = 0; c < n; ++c) {
    const double k = coef * t[c];
    const float* w = s.weights(rows[c]);
    for (std::size_t i = 0; i < V; ++i) acc[i] += k * double(w[i]);
  }
  return present;
}

RowSum::RowSum(const BakeSamples& samples, double* acc) : samples_(samples), acc_(acc) {}

void RowSum::addTrilinear(const Vec3& x, double coef) {
  std::int64_t rows[8];
  double t[8], present = 0.0;
  const int n = trilinearCorners(samples_, x, rows, t, present);
  if (count_ + n > kCapacity) flush();
  for (int c = 0; c < n; ++c) {
    int k = 0;
    while (k < count_ && rows_[k] != rows[c]) ++k;  // a row shared by several chain ends: summed once
    if (k == count_) rows_[count_] = rows[c], weights_[count_++] = 0.0;
    weights_[k] += coef * t[c];
  }
}

bool RowSum::interiorCell(const Vec3& x) const {
  std::int64_t rows[8];
  double t[8], present = 0.0;
  const int n = trilinearCorners(samples_, x, rows, t, present);
  if (!(present > 1.0 - 1e-9)) return false;  // a corner with weight but without a row
  for (int c = 0; c < n; ++c)
    if (!samples_.rowInside[std::size_t(rows[c])]) return false;
  return n > 0;
}

void RowSum::flush() {
  const std::size_t V = samples_.vertexCount;
  for (int k = 0; k < count_; ++k) {
    const float* w = samples_.weights(rows_[k]);
    const double c = weights_[k];
    for (std::size_t i = 0; i < V; ++i) acc_[i] += c * double(w[i]);
  }
  count_ = 0;
}

namespace {

// The rule along the closest point's line (surface_blend.h), level by level, scaled by `coef`.
bool addChainWeights(RowSum& sum, const CageSurfaceIndex& index, const Vec3& x0, const SurfacePoint& first, double coef,
                     double* acc) {
  const double delta = index.delta();
  Vec3 z = x0;
  SurfacePoint sp = first;
  auto addHat = [&](std::uint32_t t, const Vec3& bary, double c) {
    const Triangle& tri = index.triangle(t);
    for (int k = 0; k < 3; ++k) acc[tri[std::size_t(k)]] += c * bary[k];
  };
  for (int level = 0; level < kMaxLevels; ++level) {
    const double d = sp.distance;
    if (!(d > 0.0)) {  // on the surface: the hat values
      addHat(sp.triangle, sp.bary, coef);
      return true;
    }
    const Vec3 n = (1.0 / d) * (z - sp.point);
    double t = 0.0;
    std::uint32_t hitTriangle = 0;
    Vec3 hitBary;
    // A part thinner than delta: the ray leaves it before depth delta (hits at t >= d: the
    // ball of radius d around z is free of the surface).
    const bool hit = index.firstHit(z, n, delta - d, t, hitTriangle, hitBary);
    const double r = hit ? d + t : delta;
    const double blend = d / r;
    addHat(sp.triangle, sp.bary, coef * (1.0 - blend));
    coef *= blend;
    if (hit) {
      addHat(hitTriangle, hitBary, coef);
      return true;
    }
    z = sp.point + delta * n;
    // At least delta deep: every cell corner is an interior sample. (A point found a rounding
    // error short of delta counts as deep: its hat share would be below 1e-9.)
    if (!index.closest(z, sp) || sp.distance >= delta * (1.0 - 1e-9)) {
      sum.addTrilinear(z, coef);
      return true;
    }
    if (coef < 1e-15) break;  // what is left cannot show in the weights
  }
  if (coef < 1e-15) {
    sum.addTrilinear(z, coef);
    return true;
  }
  if (sum.interiorCell(z)) {  // every corner an interior sample: trilinear is exact enough and >= 0
    sum.addTrilinear(z, coef);
    return false;
  }
  // The level cap (an acute wedge the rule ping-pongs in): z lies between its closest point and
  // where the ray from it through z leaves the cage, so both walls' hats still give exact,
  // non-negative, linear weights there (found over every triangle: a rare path).
  double t = 0.0;
  std::uint32_t hitTriangle = 0;
  Vec3 hitBary;
  const double d = sp.distance;
  if (d > 0.0 && index.firstHitAnywhere(z, (1.0 / d) * (z - sp.point), t, hitTriangle, hitBary)) {
    const double blend = d / (d + t);
    addHat(sp.triangle, sp.bary, coef * (1.0 - blend));
    addHat(hitTriangle, hitBary, coef * blend);
  } else {
    sum.addTrilinear(z, coef);
  }
  return false;
}

}  // namespace

bool addNearSurfaceWeights(const BakeSamples& s, const CageSurfaceIndex& index, const Vec3& x, const SurfacePoint& first,
                           double* acc) {
  // A partition of unity over the chains of the triangles nearly as near as the closest one:
  // where two faces are equally near (the medial surface of a convex edge) their chains are
  // averaged, so the closest point's jump there does not show in the weights.
  SurfacePoint near[kMaxCandidates];
  double alpha[kMaxCandidates];
  const int n = index.nearTriangles(x, first.distance * (1.0 + kCandidateSpread), near, kMaxCandidates);
  double total = 0.0;
  for (int k = 0; k < n; ++k) {
    alpha[k] = 0.0;
    if (!(near[k].distance > 0.0) || !(first.distance > 0.0)) continue;
    const double closeness = 1.0 - (near[k].distance - first.distance) / (kCandidateSpread * first.distance);
    // Facing: x on the inner side of the triangle's plane (a face across a gap is not).
    const double facing = dot(x - near[k].point, index.inwardNormal(near[k].triangle)) / near[k].distance;
    alpha[k] = std::clamp(closeness, 0.0, 1.0) * std::clamp(facing / kFacingRamp, 0.0, 1.0);
    total += alpha[k];
  }
  RowSum sum(s, acc);
  bool complete = true;
  if (!(total > 0.0)) {
    complete = addChainWeights(sum, index, x, first, 1.0, acc);
  } else {
    for (int k = 0; k < n; ++k) {
      if (!(alpha[k] > 0.0)) continue;
      if (near[k].distance >= index.delta())  // the chain of a triangle this far is the plain trilinear weights
        sum.addTrilinear(x, alpha[k] / total);
      else
        complete &= addChainWeights(sum, index, x, near[k], alpha[k] / total, acc);
    }
  }
  sum.flush();
  return complete;
}

}  // namespace cagebake::detail
