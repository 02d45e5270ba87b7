// Near-surface weights of a harmonic bake (surface_blend.h).
#include "surface_blend.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/bake_levels.h"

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
    : layout_(layout),
      delta_(kBlendVoxels * layout.voxelSize),
      reach_(kLineVoxels * layout.voxelSize),
      triangles_(triangles) {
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
  fillTiles(kNearReach * delta_, nearStart_, nearTriangles_);
  fillTiles(reach_ + delta_, rayStart_, rayTriangles_);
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

// The first hit over triangles list[0 .. count) (list == nullptr: triangles 0 .. count), within
// tMax; ties keep the earlier (smaller) triangle.
bool CageSurfaceIndex::firstHitOver(const std::uint32_t* list, std::uint32_t count, const Vec3& x, const Vec3& n,
                                    double tMax, double& tHit, std::uint32_t& triangle, Vec3& baryHit) const {
  bool found = false;
  double best = tMax;
  for (std::uint32_t k = 0; k < count; ++k) {
    const std::uint32_t t = list ? list[k] : k;
    double tt = 0.0;
    Vec3 bary;
    if (!rayTriangle(t, x, n, tt, bary) || !(tt <= best) || (found && tt == best)) continue;
    best = tt;
    found = true;
    triangle = t;
    baryHit = bary;
  }
  if (found) tHit = best;
  return found;
}

bool CageSurfaceIndex::firstHit(const Vec3& x, const Vec3& n, double tMax, double& tHit, std::uint32_t& triangle,
                                Vec3& baryHit) const {
  const std::int64_t tile = tileOf(x);
  if (tile < 0) return false;
  const std::uint32_t begin = rayStart_[std::size_t(tile)], end = rayStart_[std::size_t(tile) + 1];
  return firstHitOver(rayTriangles_.data() + begin, end - begin, x, n, tMax, tHit, triangle, baryHit);
}

bool CageSurfaceIndex::firstHitAnywhere(const Vec3& x, const Vec3& n, double& tHit, std::uint32_t& triangle,
                                        Vec3& baryHit) const {
  return firstHitOver(nullptr, std::uint32_t(triangles_.size()), x, n, std::numeric_limits<double>::infinity(), tHit,
                      triangle, baryHit);
}

double CageSurfaceIndex::softReach(const Vec3& z, const Vec3& p, const Vec3& n, double bound) const {
  const std::int64_t tile = tileOf(z);
  if (tile < 0) return bound;
  for (std::uint32_t k = rayStart_[std::size_t(tile)]; k < rayStart_[std::size_t(tile) + 1]; ++k) {
    const std::uint32_t t = rayTriangles_[k];
    const Vec3 &a = corners_[3 * t], &b = corners_[3 * t + 1], &c = corners_[3 * t + 2];
    const Vec3 in = -1.0 * triangleNormal(a, b, c);
    const double toward = dot(n, in);
    if (!(toward < 0.0)) continue;  // the ray does not cross this plane outwards
    const double crossing = dot(p - a, in) / -toward;
    // (Planes through p itself, those of the triangles around it, up to rounding: not crossed.)
    if (!(crossing > 1e-9 * delta_ && crossing < bound)) continue;
    const Vec3 q = p + crossing * n;
    Vec3 bary;
    const double miss = norm(q - closestPointOnTriangle(q, a, b, c, bary));
    bound = std::min(bound, crossing + kMissSlope * miss);
  }
  return bound;
}

int CageSurfaceIndex::nearTriangles(const Vec3& x, double radius, SurfacePoint* out, int capacity) const {
  const std::int64_t tile = tileOf(x);
  if (tile < 0) return 0;
  int n = 0;
  const double r2 = radius * radius;
  for (std::uint32_t k = nearStart_[std::size_t(tile)]; k < nearStart_[std::size_t(tile) + 1]; ++k) {
    const std::uint32_t t = nearTriangles_[k];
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
  // A version-2 bake's line ends deeper than its fine band lie in coarse leaves (all corners
  // interior): their weights come from the level the runtime rule picks (bake_levels.h).
  if (!(present > 1.0 - 1e-9) && !samples_.coarseLevels.empty() && bakeSampleLevel(samples_, x) > 0) {
    addBakeWeights(samples_, x, coef, acc_);
    return;
  }
  if (count_ + n > kCapacity) flush();
  for (int c = 0; c < n; ++c) {
    int k = 0;
    while (k < count_ && rows_[k] != rows[c]) ++k;  // a row shared by several line ends: summed once
    if (k == count_) rows_[count_] = rows[c], weights_[count_++] = 0.0;
    weights_[k] += coef * t[c];
  }
}

bool RowSum::interiorCell(const Vec3& x) const {
  std::int64_t rows[8];
  double t[8], present = 0.0;
  const int n = trilinearCorners(samples_, x, rows, t, present);
  // A coarse leaf of a version-2 bake lies at least its fine band inside the cage.
  if (!(present > 1.0 - 1e-9)) return !samples_.coarseLevels.empty() && bakeSampleLevel(samples_, x) > 0;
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

// The rule of surface_blend.h from one point down: `point` is the near-surface weights at z (a
// partition over the candidate triangles' lines), `line` one line from its surface point
// through z to y, then `point` again at y unless y is deep or on the surface.
class BlendWalk {
 public:
  BlendWalk(RowSum& sum, const CageSurfaceIndex& index, double* acc) : sum_(sum), index_(index), acc_(acc) {}

  // Adds coef x the weights at z, whose closest point (distance < delta) is `closest`.
  void point(const Vec3& z, const SurfacePoint& closest, double coef, int level) {
    if (!(closest.distance > 0.0)) return addHat(closest.triangle, closest.bary, coef);  // on the surface
    if (level >= kMaxLevels) return capped(z, closest, coef);
    if (coef < kNegligible) return sum_.addTrilinear(z, coef);  // what is left cannot show in the weights
    SurfacePoint near[kMaxCandidates];
    double alpha[kMaxCandidates];
    const int n = lines_ < kMaxLines && coef >= kPartitionFloor ? candidates(z, closest, near, alpha) : 0;
    double total = 0.0;
    for (int k = 0; k < n; ++k) total += alpha[k];
    if (!(total > 0.0)) return line(z, closest, closest.distance, coef, level);
    for (int k = 0; k < n; ++k)
      if (alpha[k] > 0.0) line(z, near[k], closest.distance, coef * (alpha[k] / total), level);
  }

  bool complete() const { return complete_; }

 private:
  // The triangles nearly as near as the closest one, with their shares alpha (unnormalised):
  // where two faces are equally near (the medial surface of a convex edge) their lines are
  // averaged, so the closest point's jump there does not show in the weights.
  int candidates(const Vec3& z, const SurfacePoint& closest, SurfacePoint* near, double* alpha) const {
    const double d = closest.distance, delta = index_.delta();
    const int n = index_.nearTriangles(z, d * (1.0 + kCandidateSpread), near, kMaxCandidates);
    for (int k = 0; k < n; ++k) {
      alpha[k] = 0.0;
      const double dk = near[k].distance;
      if (!(dk > 0.0) || !(dk < delta)) continue;
      const double closeness = 1.0 - (dk - d) / (kCandidateSpread * d);
      // Facing: z on the inner side of the triangle's plane (a face across a gap is not).
      const double facing = dot(z - near[k].point, index_.inwardNormal(near[k].triangle)) / dk;
      // Fading out before depth delta, where a line would end before z (the closest line,
      // dk = d, keeps 1).
      const double fade = (delta - dk) / (delta - d);
      alpha[k] = std::clamp(closeness, 0.0, 1.0) * std::clamp(facing / kFacingRamp, 0.0, 1.0) * std::clamp(fade, 0.0, 1.0);
    }
    return n;
  }

  // The line from sp.point through z (distance d) to y = p + r(d) n, or to where it leaves
  // a part thinner than r(d). `free`: z's distance to the cage (<= d), so that the ray from z
  // meets the cage at t >= free.
  void line(const Vec3& z, const SurfacePoint& sp, double free, double coef, int level) {
    ++lines_;
    const double d = sp.distance;
    const Vec3 n = (1.0 / d) * (z - sp.point);
    const double r = index_.lineLength(d);
    double t = 0.0;
    std::uint32_t hitTriangle = 0;
    Vec3 hitBary;
    bool hit = index_.firstHit(z, n, r - d, t, hitTriangle, hitBary);
    // The line's length: r, or up to the first hit, or shorter where the ray passes close by an
    // edge it might have met (softReach: continuous where the first hit jumps); never below
    // min(d + free, r) (the ball of radius `free` around z is free of the surface, so y stays
    // inside).
    double l = hit ? d + t : r;
    const double soft = index_.softReach(z, sp.point, n, l);
    if (soft < l * (1.0 - 1e-12)) {  // (not a rounding error's worth: the hit's own term)
      hit = false;
      l = std::max(soft, std::min(d + free, r));
    }
    const double blend = d / l;
    addHat(sp.triangle, sp.bary, coef * (1.0 - blend));
    coef *= blend;
    if (hit) return addHat(hitTriangle, hitBary, coef);
    const Vec3 y = sp.point + l * n;
    SurfacePoint next;
    // At least delta deep: every cell corner is an interior sample. (A point found a rounding
    // error short of delta counts as deep: its hat share would be below 1e-9.)
    if (!index_.closest(y, next) || next.distance >= index_.delta() * (1.0 - 1e-9)) return sum_.addTrilinear(y, coef);
    point(y, next, coef, level + 1);
  }

  // The level cap (an acute wedge the rule ping-pongs in): z lies between its closest point and
  // where the ray from it through z leaves the cage, so both walls' hats still give exact,
  // non-negative, linear weights there (found over every triangle: a rare path).
  void capped(const Vec3& z, const SurfacePoint& sp, double coef) {
    complete_ = false;
    if (sum_.interiorCell(z)) return sum_.addTrilinear(z, coef);  // every corner interior: exact enough, >= 0
    const double d = sp.distance;
    double t = 0.0;
    std::uint32_t hitTriangle = 0;
    Vec3 hitBary;
    if (!index_.firstHitAnywhere(z, (1.0 / d) * (z - sp.point), t, hitTriangle, hitBary)) return sum_.addTrilinear(z, coef);
    const double blend = d / (d + t);
    addHat(sp.triangle, sp.bary, coef * (1.0 - blend));
    addHat(hitTriangle, hitBary, coef * blend);
  }

  void addHat(std::uint32_t t, const Vec3& bary, double c) {
    const Triangle& tri = index_.triangle(t);
    for (int k = 0; k < 3; ++k) acc_[tri[std::size_t(k)]] += c * bary[k];
  }

  RowSum& sum_;
  const CageSurfaceIndex& index_;
  double* acc_;
  int lines_ = 0;
  bool complete_ = true;
};

}  // namespace

bool addNearSurfaceWeights(const BakeSamples& s, const CageSurfaceIndex& index, const Vec3& x, const SurfacePoint& first,
                           double* acc) {
  RowSum sum(s, acc);
  BlendWalk walk(sum, index, acc);
  walk.point(x, first, 1.0, 0);
  sum.flush();
  return walk.complete();
}

}  // namespace cagebake::detail
