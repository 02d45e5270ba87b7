// Near-surface weights of a harmonic bake (docs/runtime.md "Near the surface"): exact hat values
// on the cage, blended along lines from surface points into the deep interior.
//
// For a point x inside the cage at distance d < delta = kBlendVoxels voxels from it, with p its
// closest point on the cage (hat weights h(p): the barycentric coordinates of p on its
// triangle), n = (x - p) / d, R = kLineVoxels voxels and L the distance from p to the next
// surface hit along n:
//
//   r(d) = R - (R - delta) d / delta                       (R at the surface, delta at depth delta)
//   S    = min over the triangles j whose plane the ray crosses outwards at t_j > 0 of
//          t_j + kMissSlope x (distance from that crossing to triangle j)      (softReach; <= L)
//   l    = r(d) when r(d) <= S, else max(S, min(d + d_x, r(d)))   (d_x: x's own distance, so the
//          ball of radius d_x around x keeps y inside)
//   y = p + l n,  s = d / l                                (so x = (1 - s) p + s y)
//   w(x) = (1 - s) h(p) + s w(y)
//
// where w(y) is h(y) when the line ends at the first hit (l = L = S: a part thinner than r(d)),
// the plain trilinear weights of the bake when y is at least delta deep (every corner of its
// cell is then an interior sample), else the same rule again at y (near convex edges and
// corners, and where S stopped the line short of an edge the ray passes close by; at most
// kMaxLevels levels). The first hit alone jumps where the ray grazes a re-entrant edge (from
// that edge's wall to a farther one); S is a minimum of continuous functions, so it does not. Every term reproduces its own point linearly, sums to 1 and is >= 0
// (hats, interior samples), so w does too, for any line length; at d = delta, y = x and w is the
// plain trilinear weights (continuous with the deep interior); at d = 0, w = h(p). The line is
// long at the surface (R = 4 delta) because the hat error at depth d is s |w(y) - h(p)|: d/R
// times the change of w along the line, which near the cage is mostly the bake's own error at
// y, about the same at any depth of a few voxels.
//
// The closest point jumps across the medial surface of a convex edge (points equally near two
// faces), and so would w. At x, and again at every y, the rule is therefore a partition of
// unity over the lines of every triangle j with d_j <= (1 + kCandidateSpread) d, each with its
// own closest point p_j and direction (x - p_j) / d_j (x still lies on each line), weighted
//   alpha_j = clamp(1 - (d_j - d) / (kCandidateSpread d), 0, 1) x clamp(cos_j / kFacingRamp, 0, 1)
//             x clamp((delta - d_j) / (delta - d), 0, 1)
// (cos_j: of the angle between x - p_j and triangle j's inward normal, so a face across a gap,
// that x lies behind, gets 0; the last factor fades a line out before d_j reaches delta, where
// it would end short of x). Every factor is continuous in x. The lines form a tree; a share
// below kPartitionFloor, or a point past kMaxLines lines, takes its closest line only (a jump
// of at most that share where its closest point switches).
//
// CageSurfaceIndex is built once per bind call from the bake's rest cage: the triangles within
// delta (closest-point queries), kNearReach x delta (near triangles) and R (rays) of each tile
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
constexpr double kNearReach = 1.0 + kCandidateSpread;  // near triangles: this many delta
constexpr double kLineVoxels = 8.0;       // R: the line's length at the surface, voxels (rays reach this far)
constexpr double kMissSlope = 1.0;        // softReach: a crossing this far per unit outside its triangle counts as farther
constexpr double kFacingRamp = 0.1;       // cosine below which a triangle's share ramps down to 0
constexpr double kPartitionFloor = 1e-7;  // a share below this takes its closest line only
constexpr int kMaxLines = 256;            // per point; past it each point takes its closest line only
constexpr double kNegligible = 1e-15;     // a share this small takes the trilinear weights where it is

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
  // The blend line's length at depth d: R - (R - delta) d / delta for d < delta (R at the
  // surface, delta at depth delta), delta beyond; world units.
  double lineLength(double d) const { return d < delta_ ? reach_ - (reach_ - delta_) * (d / delta_) : delta_; }
  // The closest point of the cage when it is nearer than delta (true), else false.
  bool closest(const Vec3& x, SurfacePoint& out) const;
  // The first surface hit of x + t n for 0 < t <= tMax (triangles near x only: valid for
  // tMax <= kLineVoxels voxels); false when none.
  bool firstHit(const Vec3& x, const Vec3& n, double tMax, double& t, std::uint32_t& triangle, Vec3& bary) const;
  // The triangles within `radius` of x with their closest points (at most `capacity`: the
  // nearest); returns how many.
  int nearTriangles(const Vec3& x, double radius, SurfacePoint* out, int capacity) const;
  Vec3 inwardNormal(std::uint32_t t) const {
    return -1.0 * triangleNormal(corners_[3 * t], corners_[3 * t + 1], corners_[3 * t + 2]);
  }
  // A continuous bound on how far the line from the surface point p along n (unit) may go
  // before it leaves the cage: min(bound, min over the triangles j whose plane the ray crosses
  // outwards at t_j > 0 of t_j + kMissSlope x miss_j), miss_j the distance from that crossing to
  // triangle j (0 for the triangle the ray meets: <= the first hit). The first hit alone jumps
  // where the ray grazes a re-entrant edge; this does not. Triangles near z (p + d n, in z's
  // tile) only: valid for bound <= R.
  double softReach(const Vec3& z, const Vec3& p, const Vec3& n, double bound) const;
  // The same over every triangle, any distance (the level cap's rare path).
  bool firstHitAnywhere(const Vec3& x, const Vec3& n, double& t, std::uint32_t& triangle, Vec3& bary) const;
  const Triangle& triangle(std::uint32_t t) const { return triangles_[t]; }

 private:
  std::int64_t tileOf(const Vec3& x) const;  // -1 off the tile grid
  bool rayTriangle(std::uint32_t t, const Vec3& x, const Vec3& n, double& tHit, Vec3& bary) const;
  void fillTiles(double reach, std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& list) const;
  bool firstHitOver(const std::uint32_t* list, std::uint32_t count, const Vec3& x, const Vec3& n, double tMax,
                    double& t, std::uint32_t& triangle, Vec3& bary) const;

  BakeGridLayout layout_;
  double delta_ = 0.0;
  double reach_ = 0.0;                 // R = kLineVoxels voxels
  std::vector<Vec3> corners_;          // 3 per triangle
  std::vector<Vec3> boxLo_, boxHi_;    // per triangle, world
  std::vector<Triangle> triangles_;
  std::int32_t tiles_[3] = {0, 0, 0};
  std::vector<std::uint32_t> tileStart_;  // tiles + 1: triangles within delta of the tile
  std::vector<std::uint32_t> tileTriangles_;
  std::vector<std::uint32_t> nearStart_;  // the same within kNearReach x delta (near triangles)
  std::vector<std::uint32_t> nearTriangles_;
  std::vector<std::uint32_t> rayStart_;   // the same within R + delta (rays, softReach)
  std::vector<std::uint32_t> rayTriangles_;
};

// Adds the near-surface weights of x (which must be inside and within delta: `first` its
// closest point) to acc[0 .. V). Returns false when a line reached the level cap with weight
// >= kNegligible left: the rest is then the trilinear weights at its last point when that
// cell's corners are all interior samples, else the hats of the two walls on the line through
// it (its closest point and where that line leaves the cage): exact, >= 0, linear either way.
bool addNearSurfaceWeights(const BakeSamples& samples, const CageSurfaceIndex& index, const Vec3& x,
                           const SurfacePoint& first, double* acc);

// Sums coef x trilinear weights of several points into acc[0 .. V), each distinct sample row
// read once (the line ends of a point share most of their corners). Fixed capacity, no heap.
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
