// Positive mean value coordinates (Lipman, Kopf, Cohen-Or & Levin 2007) for closed triangle cages.
//
//   W_i(x) = integral over the directions w of the sphere around x of
//            phi_i(p(w)) / |p(w) - x| dw,   p(w) the FIRST cage point hit along w,
//   lambda_i(x) = W_i(x) / sum_j W_j(x).
//
// This is the mean value integral (mean_value.h) restricted to the part of the cage visible from
// x, so every W_i >= 0. Inside a cage whose every face x sees whole (inside a convex cage, in the
// kernel of a star-shaped one) it is exactly mean value coordinates.
//
// Inputs: a validated Cage (the object keeps its own copy) and points x in world space. Output:
// lambda, #points by #V, row-major, double precision.
//
// How it is computed, and what is exact (docs/coordinates.md "Positive mean value coordinates"):
// from x, the visible part of a face changes only across the spherical images of the cage's
// contour edges (edges between a face x is below and one it is not). Per face, only contour
// edges that reach into its cone in front of its plane, and whose faces can hide it, count. A
// face (or a piece of one after midpoint subdivision) that none cuts is wholly visible or wholly
// hidden: one occlusion ray (Embree) to its centroid decides, and a visible one adds its
// closed-form mean value integral. A piece cut by at most 4 arcs is split exactly by their
// planes (through x) into convex cells, one ray and one closed form each. Pieces cut by more are
// subdivided, down to a solid angle of 4 pi / samples ("leaves"); a leaf counts whole or not at
// all by its centroid ray. A piece whose closed form splits over its corners with a negative
// corner (ill-conditioned: a sliver cell, or x nearly in its plane) keeps its sum, spread over
// its positive corners. So the result is exact (to rounding) except in those leaves and respread
// pieces, whose weight bounds the error: |lambda - lambda_exact|_1 <= errorBound (reported per
// point; measured figures in the docs).
//
// Guarantees (tested): lambda_i >= 0 and |sum lambda - 1| <= 1e-12 at every point; equal to mean
// value coordinates to rounding where x sees every face whole; interpolation on the surface: a
// point within kSurfaceTolerance * diagonal of a triangle gets that triangle's barycentric
// coordinates, of a vertex that vertex's unit weight. Outside the cage the same integral over
// the faces seen from outside (still >= 0, sum 1; no linear precision). Inside, linear
// precision sum lambda_i v_i = x holds in exact arithmetic (the first hits cover the whole
// sphere, so sum W_i (v_i - x) = integral of w dw = 0); the leaves' error breaks it slightly.
//
// TBB-parallel over points; bitwise the same result for any thread count (each row is computed
// on its own, and the rays are deterministic).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake {

namespace detail {
class CageOcclusion;
}

class PositiveMeanValueCoordinates {
 public:
  // Relative to the cage diagonal: points this close to a triangle or vertex are on it.
  static constexpr double kSurfaceTolerance = 1e-12;
  // Default sphere resolution: leaves of 4 pi / 16384 sr (about 1.6 degrees across).
  static constexpr std::uint32_t kDefaultSamples = 16384;
  // Accepted range of `samples` (std::invalid_argument outside it).
  static constexpr std::uint32_t kMinSamples = 16, kMaxSamples = 1u << 26;

  // Throws std::invalid_argument for samples outside [kMinSamples, kMaxSamples],
  // Error(Internal) when Embree cannot build its scene.
  explicit PositiveMeanValueCoordinates(const Cage& cage, std::uint32_t samples = kDefaultSamples);
  ~PositiveMeanValueCoordinates();

  // Per point: where it was, how exact its row is, what it cost.
  struct PointReport {
    bool inside = true;       // winding number: inside the cage (or on it)
    double errorBound = 0.0;  // bound on |lambda - lambda_exact|_1 from leaves and respread pieces (0: exact)
    std::uint32_t rays = 0;   // occlusion rays cast
    std::uint32_t leaves = 0; // pieces decided by one ray at the finest level
  };

  // Per-thread scratch space, sized for the cage (no allocation per point after the first).
  struct Workspace {
    explicit Workspace(const Cage& cage);
    std::vector<Vec3> unit;             // #V (v_j - x) / |v_j - x|
    std::vector<double> distance;       // #V |v_j - x|
    std::vector<double> height;         // #T n_t . (v0 - x): > 0 when x is below the face
    std::vector<std::int8_t> candidate; // #T 1 when the face can be seen from x's side
    std::vector<std::uint32_t> contour; // contour edges from x
    std::vector<Vec3> arcNormal;        // per contour edge: u_a x u_b
    // Per contour edge, a cap bounding its arc: the arc's middle (unit; by coordinate, for a
    // vectorised rejection loop) and the cos and sin of half the arc.
    std::vector<double> arcX, arcY, arcZ, arcCos, arcSin;
    // Per contour edge, by coordinate: its first end from x (v_a - x) and its direction (v_b - v_a),
    // for the arc rejection loop over a face's cone.
    std::vector<double> fromX, fromY, fromZ, alongX, alongY, alongZ;
    std::vector<double> arcMask;          // per contour edge, scratch of that loop
    std::vector<std::uint32_t> arcStack;  // arcs crossing the pieces being refined
    std::vector<std::uint8_t> arcKind;    // beside arcStack: 1 crossing, 2 holds an end
  };

  // lambda(x) into lambda[0 .. #V).
  void evaluate(const Vec3& x, double* lambda, Workspace& ws, PointReport* report = nullptr) const;

  struct Result {
    std::vector<double> lambda;         // #points x #V, row-major
    std::vector<std::uint8_t> inside;   // #points 1 inside (or on) the cage
    double maxErrorBound = 0.0;         // the largest PointReport::errorBound
    std::uint64_t rays = 0, leaves = 0; // totals
  };
  // Every point; `progress`, if given, is advanced by the number of finished points.
  Result evaluate(const std::vector<Vec3>& points, std::atomic<std::size_t>* progress = nullptr) const;

  const Cage& cage() const { return cage_; }
  std::uint32_t samples() const { return samples_; }

 private:
  friend class PmvcPoint;
  bool evaluateOnSurface(const Vec3& x, double* lambda, Workspace& ws) const;

  Cage cage_;
  std::uint32_t samples_;
  double leafSolidAngle_;
  double surfaceTolerance_;
  std::vector<std::array<std::uint32_t, 2>> edgeFaces_;  // #E the two faces of each edge
  std::vector<double> planeOffset_;                      // #T n_t . v0(t)
  std::vector<char> referenced_;                         // #V 0 for vertices no triangle uses
  // #T x #E: bit 0 when edge e lies wholly on the outer side of (or on) face t's plane, so it
  // cannot hide t from a point inside; bit 1 the same for the inner side and points outside.
  std::vector<std::uint8_t> edgeBeyond_;
  // #T x #T: for faces f, t: bit 0 when t lies wholly below f's plane (or on it), bit 1 above.
  std::vector<std::uint8_t> faceSide_;
  std::unique_ptr<detail::CageOcclusion> occlusion_;
};

}  // namespace cagebake
