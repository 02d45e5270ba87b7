// One point's positive mean value integral (positive_mean_value.h): the visible part of each
// candidate face, by contour arcs, occlusion rays, exact clipping and subdivision. Private to
// cagebake_bake (pmvc_visible_part.cpp).
#pragma once

#include <cstdint>

#include "cagebake/bake/positive_mean_value.h"
#include "mean_value_triangle.h"

namespace cagebake {

// A piece of face t: its corners, their barycentric coordinates on t, and which corners are cage
// vertices (their index; kNotVertex for midpoints).
struct FacePiece {
  static constexpr std::uint32_t kNotVertex = ~0u;
  Vec3 p[3];
  Vec3 bary[3];
  std::uint32_t vertex[3];
};

class PmvcPoint {
 public:
  // W: #V accumulators, zeroed by the caller. side: +1 inside the cage, -1 outside.
  PmvcPoint(const PositiveMeanValueCoordinates& pmvc, PositiveMeanValueCoordinates::Workspace& ws, const Vec3& x,
            double side, bool allVisible, double* W)
      : c_(pmvc), ws_(ws), x_(x), side_(side), allVisible_(allVisible), W_(W) {}

  // Adds the integral over the part of candidate face t that x sees.
  void addFace(std::uint32_t t);

  double total() const { return total_; }          // sum of everything added
  double ambiguous() const { return ambiguous_; }  // sum over the leaves' whole pieces
  // Bound on the L1 change of W from the pieces whose corner split was respread (addTriangle).
  double spread() const { return spread_; }
  std::uint32_t rays() const { return rays_; }
  std::uint32_t leaves() const { return leaves_; }

 private:
  enum ArcKind : std::uint8_t { kMisses = 0, kCrosses = 1 };
  // True when contour edge `arc` can cut the piece of face t seen in frame f: part of it lies
  // inside the piece's cone, in front of t's plane.
  bool cuts(std::uint32_t t, std::uint32_t arc, const detail::CornerFrame& f) const;
  void refine(std::uint32_t t, const FacePiece& piece, int depth, std::size_t arcsBegin, std::size_t arcsEnd);
  // Splits the piece by the planes of arcs [begin, end) of the stack into convex cells, each
  // wholly visible or hidden, and adds the visible ones.
  void split(std::uint32_t t, const FacePiece& piece, const detail::CornerFrame& f, std::size_t begin, std::size_t end);
  // True when contour edge `arc` lies wholly beyond face t's plane as seen from x: it cannot hide t.
  bool behind(std::uint32_t t, std::uint32_t arc) const;
  // Pushes the contour arcs that can cut whole face t onto the arc stack.
  void collectFaceArcs(std::uint32_t t, const detail::CornerFrame& f, const FacePiece& face);
  // Adds the closed-form integral of a (piece of a) face; returns what it added.
  double addTriangle(std::uint32_t t, const Vec3 p[3], const Vec3 bary[3], const detail::CornerFrame& f, bool add);
  bool visible(std::uint32_t t, const Vec3& target);  // a ray from x to a point on face t

  const PositiveMeanValueCoordinates& c_;
  PositiveMeanValueCoordinates::Workspace& ws_;
  Vec3 x_;
  double side_;
  bool allVisible_;
  double* W_;
  double total_ = 0.0, ambiguous_ = 0.0, spread_ = 0.0;
  std::uint32_t rays_ = 0, leaves_ = 0;
};

}  // namespace cagebake
