// Green coordinates for closed triangle cages (Lipman, Levin & Cohen-Or 2008), with
// Lipman's exterior extension.
//
//   omega_i(x) = integral over the cage of phi_i(p) ((p - x) . n) / (4 pi |p - x|^3) dA
//   psi_j(x)   = integral over triangle t_j of 1 / (4 pi |p - x|) dA
//
// so that, inside, sum omega = 1 and sum omega_i v_i + sum psi_j n_j = x. Deformation:
// x' = sum omega_i v'_i + sum psi_j s_j n'_j (runtime/deformer.h).
//
// Inputs: a validated Cage (the object keeps its own copy) and points x in world space. Outputs: omega (#points x #V) and
// psi (#points x #T), row-major, and a PointKind per point:
//   Inside      - the boundary integrals themselves, in closed form: per edge the line
//                 potential L_e = integral of 1/|p - x| ds, per face the signed solid angle
//                 Omega_t (Van Oosterom-Strackee); then, with h_t the height of x below face
//                 t, grad phi_l the in-plane gradient of the hat function and m_e the
//                 outward in-plane edge normals,
//                   omega_l += (phi_l(foot) Omega_t - h_t grad phi_l . sum_e m_e L_e) / 4pi
//                   psi_t    = (sum_e (m_e . (a_e - x)) L_e - h_t Omega_t) / 4pi.
//                 These are Lipman's integrals (green_lipman.h evaluates his own formulas;
//                 tests check both agree) without dividing small numbers near face planes;
//   NearSurface - on the surface (within kFaceBand * diagonal of a face). Near the surface
//                 the integrals lose accuracy only near edges and vertices (like eps /
//                 distance: 1e-12 at 1e-5 of the diagonal), so: within kEdgeBand of an edge
//                 or vertex, the integrals are taken at a reference point kEdgeDepth inside
//                 along that feature's pseudo-normal, and the offset from the reference
//                 point to x is added in the nearest face's frame (the extension below), which
//                 keeps partition of unity and linear precision exact; between kEdgeBand and
//                 2 kEdgeBand this is blended smoothly into the direct integrals. On a face,
//                 away from edges, the reference point is kFaceDepth below the face.
//   Outside     - Lipman's extension: for the nearest face t_j, x = sum alpha_k v_k +
//                 beta n_j in that face's frame; alpha is added to the face's omegas and
//                 beta to psi_j. The point then follows the face's similarity.
// Tested guarantees and tolerances are listed in docs/coordinates.md.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake {

enum class PointKind : std::uint8_t { Inside = 0, NearSurface = 1, Outside = 2 };

class GreenCoordinates {
 public:
  // Relative to the cage diagonal.
  static constexpr double kFaceBand = 1e-9;    // closer to a face than this: on the surface
  static constexpr double kFaceDepth = 1e-8;   // reference depth below a face
  static constexpr double kEdgeBand = 1e-4;    // reference point used within this of an edge
  static constexpr double kEdgeDepth = 2e-4;   // its distance from the edge or vertex (at least)
  static constexpr double kReferenceQuality = 1e-13;  // deepen the reference point until this

  explicit GreenCoordinates(const Cage& cage);

  struct Workspace {
    explicit Workspace(const Cage& cage);
    std::vector<Vec3> relative;       // #V v_j - x
    std::vector<double> distance;     // #V |v_j - x|
    std::vector<double> linePotential;  // #E integral over the edge of 1/|p - x| ds
    std::vector<double> blendOmega, blendPsi;  // second evaluation in the edge blend zone
  };

  // The boundary integrals at x as they stand (valid strictly inside, away from the
  // surface). Returns sum omega (1 inside, 0 outside: the winding number).
  double evaluateIntegrals(const Vec3& x, double* omega, double* psi, Workspace& ws) const;

  // Coordinates at any x, with the near-surface and exterior handling described above.
  PointKind evaluate(const Vec3& x, double* omega, double* psi, Workspace& ws) const;

  struct Result {
    std::vector<double> omega;       // #points x #V
    std::vector<double> psi;         // #points x #T
    std::vector<PointKind> kinds;    // #points
  };
  Result evaluate(const std::vector<Vec3>& points, std::atomic<std::size_t>* progress = nullptr) const;

  const Cage& cage() const { return cage_; }

 private:
  // Nearest triangle to x: index, closest point, its barycentric coordinates, distance.
  struct Nearest {
    std::uint32_t triangle = 0;
    Vec3 point, bary;
    double distance = 0.0;
  };
  // Triangles whose plane is farther than `within` are skipped (distance = inf if all are).
  Nearest nearestTriangle(const Vec3& x, double within) const;
  struct NearestEdge {
    std::uint32_t edge = 0;
    Vec3 point;
    double along = 0.0;  // 0 at edges[e][0], 1 at edges[e][1]
    double distance = 0.0;
  };
  NearestEdge nearestEdge(const Vec3& x) const;
  // Integrals at x; the exterior extension when x is outside.
  PointKind evaluateDirect(const Vec3& x, double* omega, double* psi, Workspace& ws) const;
  // max(|sum omega - 1|, |sum omega v + sum psi n - x| / diagonal).
  double reproductionError(const Vec3& x, const double* omega, const double* psi) const;
  // Integrals at foot - depth * direction for the first candidate direction whose point is
  // inside, offset back to x in `face`'s frame; false if no candidate is inside.
  bool evaluateFromReference(const Vec3& x, std::uint32_t face, const Vec3& foot, const Vec3* directions,
                             int count, double depth, double* omega, double* psi, Workspace& ws) const;
  // Adds (alpha(x) - alpha(ref), beta(x) - beta(ref)) of face t to omega and psi.
  void addFaceOffset(std::uint32_t t, const Vec3& x, const Vec3* reference, double* omega, double* psi) const;

  Cage cage_;  // a copy (a few KB): the object stays valid when the caller's cage goes
  // Rest geometry, flat per triangle corner k (index 3 t + k).
  std::vector<Vec3> hatGradient_;   // in-plane gradient of phi_k on t
  std::vector<Vec3> edgeOutward_;   // unit in-plane outward normal of edge (t[k], t[k+1])
  std::vector<Vec3> edgeDirection_; // #E unit direction of edge (a, b)
};

}  // namespace cagebake
