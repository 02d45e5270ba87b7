// The mean value integral over one planar triangle, in closed form (Ju, Schaefer & Warren 2005),
// for positive_mean_value.cpp, which integrates faces and pieces of faces one at a time. The
// same formula as mean_value.cpp (which shares the per-edge terms between the faces of a cage).
// Private to cagebake_bake.
#pragma once

#include <cmath>

#include "cagebake/grids/vec3.h"

namespace cagebake::detail {

// A triangle p0 p1 p2 seen from x: unit vectors, distances, and the arcs' cross products.
struct CornerFrame {
  Vec3 u[3];          // (p_k - x) / |p_k - x|
  double d[3];        // |p_k - x|
  Vec3 edgeCross[3];  // u_k x u_{k+1}
};

inline CornerFrame cornerFrame(const Vec3& x, const Vec3 p[3]) {
  CornerFrame f;
  for (int k = 0; k < 3; ++k) {
    const Vec3 r = p[k] - x;
    f.d[k] = norm(r);
    f.u[k] = (1.0 / f.d[k]) * r;  // p_k != x: points on the cage are handled before
  }
  for (int k = 0; k < 3; ++k) f.edgeCross[k] = cross(f.u[k], f.u[(k + 1) % 3]);
  return f;
}

// corner[k] = integral over the triangle's spherical image of psi_k(p) / |p - x| dw, psi_k the
// triangle's own linear hat functions, with the sign of `determinant` = det(p0 - x, p1 - x,
// p2 - x) (positive when x is below the plane of a counter-clockwise triangle). A determinant of
// 0 (x in the triangle's plane: no solid angle) gives 0.
inline void meanValueTriangle(const CornerFrame& f, double determinant, double corner[3]) {
  if (determinant == 0.0) {
    corner[0] = corner[1] = corner[2] = 0.0;
    return;
  }
  Vec3 m{};
  for (int k = 0; k < 3; ++k) {
    // Half the arc length times the unit normal of the arc's plane; atan2 is accurate on [0, pi].
    const double sine = norm(f.edgeCross[k]);
    if (sine > 0.0) m = m + (0.5 * std::atan2(sine, dot(f.u[k], f.u[(k + 1) % 3])) / sine) * f.edgeCross[k];
  }
  // m = sum_k w_k u_k by Cramer's rule; one shared 1/det(u) = d0 d1 d2 / det(p - x).
  const double inverseD = f.d[0] * f.d[1] * f.d[2] / determinant;
  for (int k = 0; k < 3; ++k) corner[k] = dot(f.edgeCross[(k + 1) % 3], m) * inverseD / f.d[k];
}

// Signed solid angle of the spherical triangle (u0, u1, u2) (Van Oosterom & Strackee 1983).
inline double solidAngle(const Vec3& u0, const Vec3& u1, const Vec3& u2) {
  return 2.0 * std::atan2(det(u0, u1, u2), 1.0 + dot(u0, u1) + dot(u1, u2) + dot(u2, u0));
}

}  // namespace cagebake::detail
