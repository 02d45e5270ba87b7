// Near-surface weights of a harmonic bake (docs/runtime.md "Near the surface"): exact hat values
// on the cage, blended along the line from the closest surface point into the deep interior.
//
// For a point x inside the cage at distance d < delta = kBlendVoxels voxels from it, with p its
// closest point on the cage (hat weights h(p): the barycentric coordinates of p on its
// triangle), n = (x - p) / d and L the distance from p to the next surface hit along n:
//
//   r    = min(delta, L),  y = p + r n,  s = d / r         (so x = (1 - s) p + s y)
//   w(x) = (1 - s) h(p) + s w(y)
//
// where w(y) is h(y) when the ray hit the surface (r = L: a part thinner than delta), the
// plain trilinear weights of the bake when y is at least delta deep (every corner of its cell is
// then an interior sample), else the same rule again at y (near convex edges and corners, at
// most kMaxLevels times). Every term reproduces its own point linearly, sums to 1 and is >= 0
// (hats, interior samples), so w does too; at d = delta, y = x and w is the plain trilinear
// weights (continuous with the deep interior); at d = 0, w = h(p).
//
// The closest point jumps across the medial surface of a convex edge (points equally near two
// faces), and so would w. At x, the first level is therefore a partition of unity over the
// "chains" above started at every triangle j with d_j <= (1 + kCandidateSpread) d, each with
// its own closest point p_j and direction (x - p_j) / d_j (x still lies on each line), weighted
//   alpha_j = clamp(1 - (d_j - d) / (kCandidateSpread d), 0, 1) x clamp(cos_j / kFacingRamp, 0, 1)
// (cos_j: of the angle between x - p_j and triangle j's inward normal; a face across a gap, that
// x lies behind, gets 0); a triangle at d_j >= delta contributes the plain trilinear weights at x.
// Both factors are continuous in x, so the first level is; deeper levels keep their jumps,
// damped by s (measured in docs/runtime.md).
//
// CageSurfaceIndex is built once per bind call from the bake's rest cage: the triangles within
// delta (closest-point queries) and within kRayReach x delta (rays, near triangles) of each tile
// of 4^3 cells, as dense CSR tile tables (triangles in increasing index). Queries allocate
// nothing and are deterministic (fixed order, ties to the smaller triangle).
#pragma once

#include <cstdint>
#include <vector>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::detail {

constexpr double kBlendVoxels = 2.0;  // > sqrt(3): a cell around a point this deep has interior corners only
constexpr int kMaxLevels = 8;
constexpr int kMaxCandidates = 16;
constexpr double kCandidateSpread = 0.5;  // triangles up to (1 + this) x the closest distance share
constexpr double kRayReach = 1.0 + kCandidateSpread;  // ray casts and near triangles: this many delta
constexpr double kFacingRamp = 0.1;       // cosine below which a triangle's share ramps down to 0

struct SurfacePoint {
  double distance = 0.0;  // |x - p|, world units
  Vec3 point;             // p
  std::uint32_t triangle = 0;
  Vec3 bary;              // of p on the triangle (>= 0, sum 1)
};

class CageSurfaceIndex {
 public:
  CageSurfaceIndex(const BakeGridLayout& layout, const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles);

  double delta() const { return delta_; }
  // The closest point of the cage when it is nearer than delta (true), else false.
  bool closest(const Vec3& x, SurfacePoint& out) const;
  // The first surface hit of x + t n for 0 < t <= tMax (triangles near x only: valid for
  // tMax <= kRayReach x delta); false when none.
  bool firstHit(const Vec3& x, const Vec3& n, double tMax, double& t, std::uint32_t& triangle, Vec3& bary) const;
  // The triangles within `radius` of x with their closest points (at most `capacity`: the
  // nearest); returns how many.
  int nearTriangles(const Vec3& x, double radius, SurfacePoint* out, int capacity) const;
  Vec3 inwardNormal(std::uint32_t t) const {
    return -1.0 * triangleNormal(corners_[3 * t], corners_[3 * t + 1], corners_[3 * t + 2]);
  }
  // The same over every triangle, any distance (the level cap's rare path).
  bool firstHitAnywhere(const Vec3& x, const Vec3& n, double& t, std::uint32_t& triangle, Vec3& bary) const;
  const Triangle& triangle(std::uint32_t t) const { return triangles_[t]; }

 private:
  std::int64_t tileOf(const Vec3& x) const;  // -1 off the tile grid
  bool rayTriangle(std::uint32_t t, const Vec3& x, const Vec3& n, double& tHit, Vec3& bary) const;
  void fillTiles(double reach, std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& list) const;

  BakeGridLayout layout_;
  double delta_ = 0.0;
  std::vector<Vec3> corners_;          // 3 per triangle
  std::vector<Vec3> boxLo_, boxHi_;    // per triangle, world
  std::vector<Triangle> triangles_;
  std::int32_t tiles_[3] = {0, 0, 0};
  std::vector<std::uint32_t> tileStart_;  // tiles + 1: triangles within delta of the tile
  std::vector<std::uint32_t> tileTriangles_;
  std::vector<std::uint32_t> rayStart_;   // the same within kRayReach x delta (rays, near triangles)
  std::vector<std::uint32_t> rayTriangles_;
};

// Adds the near-surface weights of x (which must be inside and within delta: `first` its
// closest point) to acc[0 .. V). Returns false when a chain reached the level cap with weight
// >= 1e-15 left: the rest is then the trilinear weights at the last point when its cell's
// corners are all interior samples, else the hats of the two walls on the line through it (its
// closest point and where that line leaves the cage): exact, >= 0, linear either way.
bool addNearSurfaceWeights(const BakeSamples& samples, const CageSurfaceIndex& index, const Vec3& x,
                           const SurfacePoint& first, double* acc);

// Sums coef x trilinear weights of several points into acc[0 .. V), each distinct sample row
// read once (the chain ends of a point share most of their corners). Fixed capacity, no heap.
class RowSum {
 public:
  RowSum(const BakeSamples& samples, double* acc);
  void addTrilinear(const Vec3& x, double coef);  // over the valued corners, normalised by their t_c
  void flush();                                   // adds the pending rows to acc
  bool interiorCell(const Vec3& x) const;         // every corner of x's cell (t_c > 0) is an interior sample

 private:
  static constexpr int kCapacity = 96;
  const BakeSamples& samples_;
  double* acc_;
  int count_ = 0;
  std::int64_t rows_[kCapacity];
  double weights_[kCapacity];
};

// Adds coef x the trilinear weights at x over the valued corners of its cell, divided by the
// sum of their t_c; returns that sum (0: no valued corner, nothing added).
double addTrilinearWeights(const BakeSamples& samples, const Vec3& x, double coef, double* acc);

}  // namespace cagebake::detail
