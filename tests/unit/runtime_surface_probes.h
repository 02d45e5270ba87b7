// Probe points and row helpers shared by the near-surface tests (runtime_surface_test.cpp,
// runtime_surface_heldout_test.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/binder.h"
#include "runtime_test_bake.h"

namespace cagebake::testing {

// A point of the cage and its hat weights (the barycentric coordinates on its triangle).
struct OnFace {
  Vec3 point;
  std::uint32_t triangle;
  Vec3 bary;
};

// Random points of random faces: `mode` 0 anywhere on the face, 1 within 1e-3 (barycentric)
// of an edge, 2 within 1e-3 of a vertex.
inline std::vector<OnFace> facePoints(const Cage& cage, std::size_t count, int mode, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<OnFace> out;
  for (std::size_t n = 0; n < count; ++n) {
    const auto t = std::uint32_t(rng() % cage.triangleCount());
    double b[3];
    if (mode == 0) {
      double a = u(rng), c = u(rng);
      if (a + c > 1) a = 1 - a, c = 1 - c;
      b[0] = 1 - a - c, b[1] = a, b[2] = c;
    } else {
      const int k = int(rng() % 3);
      b[k] = 1e-3 * u(rng);
      const int k2 = (k + 1) % 3;
      b[k2] = mode == 2 ? 1e-3 * u(rng) : (1 - b[k]) * u(rng);
      b[3 - k - k2] = 1 - b[k] - b[k2];
    }
    const Triangle& tri = cage.triangles[t];
    const Vec3 p = b[0] * cage.vertices[tri[0]] + b[1] * cage.vertices[tri[1]] + b[2] * cage.vertices[tri[2]];
    out.push_back({p, t, {b[0], b[1], b[2]}});
  }
  return out;
}

inline Vec3 inwardNormal(const Cage& cage, std::uint32_t t) {
  const Triangle& tri = cage.triangles[t];
  return -triangleNormal(cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]]);
}

inline std::vector<double> denseRow(const SparseRows& w, std::size_t p, std::size_t V) {
  std::vector<double> d(V, 0.0);
  for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) d[w.columns[k]] = w.values[k];
  return d;
}

inline HarmonicBinding bindAll(const TestBake& b, const std::vector<Vec3>& points) {
  HarmonicBindOptions options;
  options.threshold = 0.0;  // every weight, so the figures are of the full rows
  options.outside = OutsidePolicy::Defer;
  return bindHarmonicPoints(b.file, points, options);
}

inline double maxDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

}  // namespace cagebake::testing
