// Probe points and row helpers shared by the near-surface tests (runtime_surface_test.cpp,
// runtime_surface_heldout_test.cpp) and tests/bench/surface_bench.cpp. The generators draw their
// random numbers in a fixed order, so each caller's points are the same on every run.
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
#include "test_cages.h"

namespace cagebake::testing {

// A point of the cage and its hat weights (the barycentric coordinates on its triangle).
struct OnFace {
  Vec3 point;
  std::uint32_t triangle;
  Vec3 bary;
};

// A random point of a random face, drawn from rng (u: uniform on [0, 1)): `mode` 0 anywhere on
// the face, 1 within 1e-3 (barycentric) of an edge, 2 within 1e-3 of a vertex.
inline OnFace randomFacePoint(const Cage& cage, int mode, std::mt19937_64& rng, std::uniform_real_distribution<double>& u) {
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
  return {p, t, {b[0], b[1], b[2]}};
}

// `count` random points of random faces (randomFacePoint) from their own generator.
inline std::vector<OnFace> facePoints(const Cage& cage, std::size_t count, int mode, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<OnFace> out;
  for (std::size_t n = 0; n < count; ++n) out.push_back(randomFacePoint(cage, mode, rng, u));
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

// The hat weights of a face point (its barycentric coordinates on its triangle's vertices).
inline std::vector<double> hatRow(const Cage& cage, const OnFace& f) {
  std::vector<double> hat(cage.vertexCount(), 0.0);
  for (int k = 0; k < 3; ++k) hat[cage.triangles[f.triangle][std::size_t(k)]] += f.bary[k];
  return hat;
}

// Points "on the faces": face points (perMode of each mode, facePoints(seed + mode)) moved inside
// by up to 1e-6 x diagonal (the depth drawn from rngSeed), those with winding number >= 1/2
// (beside a re-entrant edge a moved point is outside). faces[i] is points[i]'s face point.
inline void pointsOnFaces(const Cage& cage, std::size_t perMode, unsigned seed, unsigned rngSeed, std::vector<Vec3>& points,
                          std::vector<OnFace>& faces) {
  std::mt19937_64 rng(rngSeed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int mode = 0; mode < 3; ++mode)
    for (const OnFace& f : facePoints(cage, perMode, mode, seed + unsigned(mode))) {
      const Vec3 x = f.point + (1e-6 * cage.diagonal * std::max(1e-3, u(rng))) * inwardNormal(cage, f.triangle);
      if (windingNumber(cage, x) < 0.5) continue;
      points.push_back(x);
      faces.push_back(f);
    }
}

// Points inside near the cage: `samples` uniform inside points (samplePoints(seed)), then face
// points (perMode of each mode, facePoints(seed + 2 + mode)) moved inside by up to `voxels`
// voxels (h world units), for 30% of those on whole faces up to 3 (the depths drawn from
// seed + 1); those inside and off the surface by more than 1e-9 x diagonal.
inline std::vector<Vec3> pointsNearFaces(const Cage& cage, double h, std::size_t samples, std::size_t perMode, unsigned seed,
                                         double voxels) {
  std::vector<Vec3> points = samplePoints(cage, samples, true, 0.0, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int mode = 0; mode < 3; ++mode)
    for (const OnFace& f : facePoints(cage, perMode, mode, seed + 2 + unsigned(mode))) {
      const double depth = (mode == 0 && u(rng) < 0.3 ? 3.0 : voxels) * h * u(rng);
      const Vec3 x = f.point + depth * inwardNormal(cage, f.triangle);
      if (windingNumber(cage, x) > 0.5 && distanceToSurface(cage, x) > 1e-9 * cage.diagonal) points.push_back(x);
    }
  return points;
}

// Partition of unity, linear precision and the smallest weight over bound rows.
struct RowChecks {
  double minW = 0.0, maxUnity = 0.0, maxLinear = 0.0;  // linear: |sum w v - x| / diagonal
  std::size_t nonFinite = 0;                           // weights that are NaN or infinite
  void add(const SparseRows& w, std::size_t p, const Cage& cage, const Vec3& x) {
    double sum = 0.0;
    Vec3 y;
    for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) {
      const double v = w.values[k];
      if (!std::isfinite(v)) ++nonFinite;
      minW = std::min(minW, v);
      sum += v;
      y += v * cage.vertices[w.columns[k]];
    }
    maxUnity = std::max(maxUnity, std::fabs(sum - 1.0));
    maxLinear = std::max(maxLinear, norm(y - x) / cage.diagonal);
  }
};

// f(t1, t2, shared, other) for every pair of triangles t1 < t2 that share an edge (shared: its
// two vertices in t2's order; other: t2's third vertex).
template <class F>
void forEachSharedEdge(const Cage& cage, F&& f) {
  const auto& T = cage.triangles;
  for (std::size_t t1 = 0; t1 < T.size(); ++t1)
    for (std::size_t t2 = t1 + 1; t2 < T.size(); ++t2) {
      std::uint32_t shared[2];
      int n = 0, other = -1;
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t v = T[t2][std::size_t(j)];
        const bool inFirst = v == T[t1][0] || v == T[t1][1] || v == T[t1][2];
        if (inFirst && n < 2) shared[n++] = v;
        else if (!inFirst) other = int(v);
      }
      if (n != 2 || other < 0) continue;
      f(t1, t2, shared, std::uint32_t(other));
    }
}

// The largest change of a weight between the rows of each pair (p, p + 1), p even.
inline double largestPairChange(const HarmonicBinding& bound, std::size_t pointCount, std::size_t V) {
  double worst = 0.0;
  for (std::size_t p = 0; p + 1 < pointCount; p += 2)
    worst = std::max(worst, maxDifference(denseRow(bound.weights, p, V), denseRow(bound.weights, p + 1, V)));
  return worst;
}

}  // namespace cagebake::testing
