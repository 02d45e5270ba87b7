// Mean value coordinates for closed triangle cages (Ju, Schaefer & Warren 2005).
//
//   W_i(x) = integral over the cage of phi_i(p) ((p - x) . n) / |p - x|^4 dA,
//   lambda_i(x) = W_i(x) / sum_j W_j(x).
//
// Inputs: a validated Cage (#V vertices, #T triangles; the object keeps its own copy) and points x in world space,
// inside or outside the cage. Output: lambda, #points by #V, row-major, double precision.
// Guarantees (tested, docs/coordinates.md): sum lambda = 1 and sum lambda_i v_i = x to
// rounding (~1e-13 relative to the cage diagonal) inside and outside; barycentric
// coordinates on a tetrahedron; exact interpolation on the surface: a point within
// kSurfaceTolerance * diagonal of a triangle gets that triangle's barycentric coordinates,
// of a vertex that vertex's unit weight.
//
// Evaluation shares per-vertex unit vectors and per-edge angles between the triangles that
// use them, and splits each triangle's mean vector across its corners by Cramer's rule, so
// the mean vectors of a closed cage cancel exactly. TBB-parallel over points; the result
// does not depend on the thread count (each row is computed independently).
#pragma once

#include <atomic>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake {

class MeanValueCoordinates {
 public:
  // Relative to the cage diagonal: points this close to a triangle or vertex are on it.
  static constexpr double kSurfaceTolerance = 1e-12;

  explicit MeanValueCoordinates(const Cage& cage);

  // Per-thread scratch space, sized for the cage (no allocation per point).
  struct Workspace {
    explicit Workspace(const Cage& cage);
    std::vector<Vec3> unit;         // #V (v_j - x) / |v_j - x|
    std::vector<double> distance;   // #V |v_j - x|
    std::vector<double> inverseDistance;  // #V 1 / |v_j - x| (0 at a vertex)
    std::vector<Vec3> edgeMean;     // #E  theta_e / 2 * n_e, n_e the unit normal of plane (x, a, b)
    std::vector<Vec3> edgeCross;    // #E  u_a x u_b (normal of that plane, not normalised)
    std::vector<double> height;     // #T  signed distance of x below each face plane
  };

  // lambda(x) into lambda[0 .. #V).
  void evaluate(const Vec3& x, double* lambda, Workspace& ws) const;

  // lambda at every point: #points x #V row-major. `progress`, if given, is advanced by the
  // number of finished points (for a progress display polled from another thread).
  std::vector<double> evaluate(const std::vector<Vec3>& points, std::atomic<std::size_t>* progress = nullptr) const;

  const Cage& cage() const { return cage_; }

 private:
  // True (and lambda set) when x is on a vertex or triangle of the cage. Fills ws.height.
  bool evaluateOnSurface(const Vec3& x, double* lambda, Workspace& ws) const;

  Cage cage_;  // a copy (a few KB): the object stays valid when the caller's cage goes
  double surfaceTolerance_;
  std::vector<double> planeOffset_;  // #T  n_t . v0(t)
  std::vector<char> referenced_;     // #V  0 for vertices no triangle uses
};

}  // namespace cagebake
