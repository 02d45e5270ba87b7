#include "cagebake/bake/green_lipman.h"

#include <algorithm>
#include <cmath>

#include "lipman_integrals.h"

namespace cagebake {

double greenCoordinatesLipmanForm(const Cage& cage, const Vec3& x, double* omega, double* psi) {
  const double planeTolerance = 1e-12 * cage.diagonal;
  std::fill(omega, omega + cage.vertexCount(), 0.0);
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    const Triangle& tri = cage.triangles[t];
    const Vec3& n = cage.normals[t];
    const Vec3 v[3] = {cage.vertices[tri[0]] - x, cage.vertices[tri[1]] - x, cage.vertices[tri[2]] - x};
    const double height = dot(v[0], n);
    const Vec3 p = height * n;
    double signedSum = 0.0;
    Vec3 N[3];
    double edgeIntegral[3];
    for (int l = 0; l < 3; ++l) {
      const Vec3& a = v[l];
      const Vec3& b = v[(l + 1) % 3];
      const double orientation = dot(cross(a - p, b - p), n);
      if (orientation != 0.0) signedSum += (orientation > 0.0 ? 1.0 : -1.0) * detail::gcTriInt(p, a, b);
      edgeIntegral[l] = detail::gcEdgeInt(a, b);  // GCTriInt(0, v_{l+1}, v_l, 0)
      N[l] = normalized(cross(b, a));
    }
    const double integral = -std::abs(signedSum);
    psi[t] = -integral;
    if (std::abs(height) <= planeTolerance) continue;
    Vec3 w = integral * n;
    for (int l = 0; l < 3; ++l) w += edgeIntegral[l] * N[l];
    for (int l = 0; l < 3; ++l) {
      const Vec3& Nn = N[(l + 1) % 3];
      const double denominator = dot(Nn, v[l]);
      if (denominator != 0.0) omega[tri[l]] += dot(Nn, w) / denominator;
    }
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < cage.vertexCount(); ++j) sum += omega[j];
  return sum;
}

}  // namespace cagebake
