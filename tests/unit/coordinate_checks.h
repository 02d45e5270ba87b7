// Helpers shared by the coordinate property tests.
#pragma once

#include <cmath>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake::testing {

inline double unityError(const double* w, std::size_t n) {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += w[i];
  return std::abs(s - 1.0);
}

// |sum w_i v_i (+ sum psi_j n_j) - x| / diagonal.
inline double linearError(const Cage& cage, const double* w, const double* psi, const Vec3& x) {
  Vec3 r;
  for (std::size_t i = 0; i < cage.vertexCount(); ++i) r += w[i] * cage.vertices[i];
  if (psi)
    for (std::size_t t = 0; t < cage.triangleCount(); ++t) r += psi[t] * cage.normals[t];
  return norm(r - x) / cage.diagonal;
}

inline bool allFinite(const double* w, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(w[i])) return false;
  return true;
}

}  // namespace cagebake::testing
