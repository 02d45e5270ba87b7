// How far outside its cage a point may be for closed-form coordinates (docs/cli.md, bind
// "Reach"). Outside the cage both are extrapolations that cancel more and more with distance;
// measured on the unit cube (distance from the bounding-box centre in cage diagonals):
//   mean value linear precision 3.5e-12 .. 1.4e-10 x diagonal at 1e2, 4.2e-9 at 980 (one
//   direction), 3.1e-6 .. 1.4e-4 at 1e4, 0.29 .. 3e2 at 1e6, NaN at 1e16;
//   Green (Lipman's extension) unity error 7.4e-10 at 1e8, 6e-8 at 1e9, 1.4e-4 at 1e12, 1.0 at 1e20.
// Points beyond the reach are refused (most likely a model in other units) rather than bound
// to silently wrong weights.
#pragma once

#include <cstdint>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

constexpr double kMeanValueReach = 1e3;  // cage diagonals
constexpr double kGreenReach = 1e8;

// The first point farther than `reach` cage diagonals from the cage's bounding-box centre
// (its distance in diagonals in *away), or -1 when there is none.
inline std::int64_t firstPointBeyondReach(const Cage& cage, const std::vector<Vec3>& points, double reach, double* away) {
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  for (std::size_t p = 0; p < points.size(); ++p) {
    const double d = norm(points[p] - centre) / cage.diagonal;
    if (d > reach) {
      if (away) *away = d;
      return std::int64_t(p);
    }
  }
  return -1;
}

}  // namespace cagebake
