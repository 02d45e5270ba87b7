// Green coordinates for closed triangle cages (Lipman, Levin & Cohen-Or 2008), with
// Lipman's exterior extension.
//
//   omega_i(x) = integral over the cage of phi_i(p) ((p - x) . n) / (4 pi |p - x|^3) dA
//   psi_j(x)   = integral over triangle t_j of 1 / (4 pi |p - x|) dA
//
// so that, inside, sum omega = 1 and sum omega_i v_i + sum psi_j n_j = x. Deformation:
// x' = sum omega_i v'_i + sum psi_j s_j n'_j (runtime/deformer.h).
//
// Inputs: a validated Cage and points x in world space. Outputs: omega (#points x #V) and
// psi (#points x #T), row-major, and a PointKind per point:
//   Inside      - the boundary integrals themselves (closed form, methods.md section 3);
//   NearSurface - within kNearSurface * diagonal of the cage: the integrals are evaluated
//                 at a reference point moved kReferenceDepth * diagonal inside along the
//                 pseudo-normal of the closest surface point, and the offset from it is
//                 added in the closest face's frame (exact linear precision, continuous);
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
  static constexpr double kPlaneTolerance = 1e-12;  // x in a triangle's plane: no omega part
  static constexpr double kNearSurface = 1e-6;      // band handled by the reference point
  static constexpr double kReferenceDepth = 4e-6;   // depth of that reference point

  explicit GreenCoordinates(const Cage& cage);

  struct Workspace {
    explicit Workspace(const Cage& cage);
    std::vector<Vec3> relative;       // #V v_j - x
    std::vector<double> edgeIntegral; // #E GCTriInt(0, a, b, 0), shared by the two faces
    std::vector<Vec3> edgeNormal;     // #E normalize((b - x) x (a - x)) for edge (a, b)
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
  Nearest nearestTriangle(const Vec3& x) const;
  bool withinNearBand(const Vec3& x) const;
  Vec3 pseudoNormal(const Nearest& nearest) const;
  // Adds (alpha(x) - alpha(ref), beta(x) - beta(ref)) of face t to omega and psi.
  void addFaceOffset(std::uint32_t t, const Vec3& x, const Vec3* reference, double* omega, double* psi) const;

  const Cage& cage_;
  double planeTolerance_, nearSurface_, referenceDepth_;
};

}  // namespace cagebake
