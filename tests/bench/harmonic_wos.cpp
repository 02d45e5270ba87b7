// cagebake_wos CAGE X,Y,Z [X,Y,Z ...] [--walks N] [--epsilon E] [--seed S]
//
// An independent reference for harmonic coordinates at a few points: walk on spheres (Muller
// 1956). From x, jump to a uniformly random point of the largest empty sphere (radius = distance
// to the cage) until within epsilon x bbox diagonal of the cage; there the walk reads the
// boundary data at the closest cage point, whose hat functions are that triangle's barycentric
// coordinates. w_i(x) = E[hat_i(exit)] for the harmonic function with that data, so the mean
// over N walks estimates every vertex's weight at once, with a standard error printed beside it,
// and no grid, discretisation or linear solve in common with the bake (docs/bake.md "Accuracy").
// The only bias is the epsilon shell: |bias| <= epsilon x diagonal x max |grad w|.
//
// Output (stdout): JSON {"cage", "diagonal", "epsilon", "walks", "points": [{"x", "mean_steps",
// "max_steps", "unfinished", "w": [...], "stderr": [...]}]}; stderr: one summary line per point.
// Deterministic for any thread count: walks run in fixed chunks, each with its own seeded
// generator, and the chunk sums are added in chunk order. Built by default, not run by CI.
// Exit status 0; 64 usage; the cage reader's codes (65, 66) for a bad or missing cage.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench_main.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"

namespace {

using cagebake::Cage;
using cagebake::Vec3;

constexpr std::int64_t kChunk = 1024;    // walks per generator and per partial sum
constexpr int kMaxSteps = 100000;        // a walk that has not reached the shell by then is dropped

struct Closest {
  double distance;
  std::uint32_t triangle;
  Vec3 bary;
};

Closest closestOnCage(const Cage& cage, const Vec3& x) {
  Closest best{std::numeric_limits<double>::infinity(), 0, {}};
  for (std::uint32_t t = 0; t < cage.triangleCount(); ++t) {
    const auto& tri = cage.triangles[t];
    Vec3 bary;
    const Vec3 q = cagebake::closestPointOnTriangle(x, cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]], bary);
    const double d = norm(q - x);
    if (d < best.distance) best = {d, t, bary};
  }
  return best;
}

struct PointResult {
  std::vector<double> sum, sumSquares;
  std::int64_t finished = 0, unfinished = 0, steps = 0;
  int maxSteps = 0;
};

PointResult walk(const Cage& cage, const Vec3& start, std::int64_t walks, double shell, std::uint64_t seed,
                 std::uint64_t pointIndex) {
  const std::size_t V = cage.vertexCount();
  const std::int64_t chunks = (walks + kChunk - 1) / kChunk;
  std::vector<PointResult> partial(static_cast<std::size_t>(chunks));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, chunks, 1), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t c = r.begin(); c < r.end(); ++c) {
      PointResult& out = partial[static_cast<std::size_t>(c)];
      out.sum.assign(V, 0.0);
      out.sumSquares.assign(V, 0.0);
      std::mt19937_64 rng(seed ^ (0x9E3779B97F4A7C15ull * (pointIndex + 1)) ^ (0xBF58476D1CE4E5B9ull * std::uint64_t(c + 1)));
      std::uniform_real_distribution<double> uniform(0.0, 1.0);
      const std::int64_t n = std::min(kChunk, walks - c * kChunk);
      for (std::int64_t k = 0; k < n; ++k) {
        Vec3 x = start;
        int steps = 0;
        for (; steps < kMaxSteps; ++steps) {
          const Closest h = closestOnCage(cage, x);
          if (h.distance <= shell) {
            const auto& tri = cage.triangles[h.triangle];
            for (int j = 0; j < 3; ++j) {
              out.sum[tri[j]] += h.bary[j];
              out.sumSquares[tri[j]] += h.bary[j] * h.bary[j];
            }
            ++out.finished;
            break;
          }
          const double z = 2.0 * uniform(rng) - 1.0, phi = 2.0 * M_PI * uniform(rng);
          const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
          x += h.distance * Vec3{s * std::cos(phi), s * std::sin(phi), z};
        }
        if (steps == kMaxSteps) ++out.unfinished;
        out.steps += steps;
        out.maxSteps = std::max(out.maxSteps, steps);
      }
    }
  });
  PointResult total;
  total.sum.assign(V, 0.0);
  total.sumSquares.assign(V, 0.0);
  for (const PointResult& p : partial) {
    for (std::size_t v = 0; v < V; ++v) {
      total.sum[v] += p.sum[v];
      total.sumSquares[v] += p.sumSquares[v];
    }
    total.finished += p.finished;
    total.unfinished += p.unfinished;
    total.steps += p.steps;
    total.maxSteps = std::max(total.maxSteps, p.maxSteps);
  }
  return total;
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s CAGE X,Y,Z [X,Y,Z ...] [--walks N] [--epsilon E] [--seed S]\n"
               "  walk-on-spheres estimate of every harmonic coordinate at each point (inside the cage)\n"
               "  --walks    walks per point (default 200000; standard error ~ 0.5 / sqrt(N))\n"
               "  --epsilon  stopping shell, x bbox diagonal (default 1e-5)\n"
               "  --seed     generator seed (default 1)\n",
               argv0);
  return 64;
}

int run(int argc, char** argv) {
  std::string cagePath;
  std::vector<Vec3> points;
  std::int64_t walks = 200000;
  double epsilon = 1e-5;
  std::uint64_t seed = 1;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    char* end = nullptr;
    if (a == "--walks" && k + 1 < argc) {
      walks = std::strtoll(argv[++k], &end, 10);
      if (*end != '\0' || walks < 1) return usage(argv[0]);
    } else if (a == "--epsilon" && k + 1 < argc) {
      epsilon = std::strtod(argv[++k], &end);
      if (*end != '\0' || !(epsilon > 0.0 && epsilon < 0.1)) return usage(argv[0]);
    } else if (a == "--seed" && k + 1 < argc) {
      seed = std::strtoull(argv[++k], &end, 10);
      if (*end != '\0') return usage(argv[0]);
    } else if (cagePath.empty() && a.rfind("--", 0) != 0) {
      cagePath = a;
    } else {
      double c[3];
      if (std::sscanf(a.c_str(), "%lf,%lf,%lf", &c[0], &c[1], &c[2]) != 3) return usage(argv[0]);
      points.push_back({c[0], c[1], c[2]});
    }
  }
  if (cagePath.empty() || points.empty()) return usage(argv[0]);
  const Cage cage = cagebake::loadCage(cagePath);
  const double diagonal = norm(cage.boundsMax - cage.boundsMin);
  const double shell = epsilon * diagonal;

  nlohmann::json out = {{"cage", cagePath}, {"diagonal", diagonal}, {"epsilon", epsilon}, {"walks", walks}};
  out["points"] = nlohmann::json::array();
  for (std::size_t p = 0; p < points.size(); ++p) {
    const Vec3& x = points[p];
    if (cagebake::windingNumber(cage.vertices, cage.triangles, x) < 0.5) {
      std::fprintf(stderr, "cagebake_wos: point %zu (%g, %g, %g) is outside the cage; skipped\n", p, x.x, x.y, x.z);
      continue;
    }
    const PointResult r = walk(cage, x, walks, shell, seed, p);
    const double n = double(std::max<std::int64_t>(r.finished, 1));
    std::vector<double> mean(cage.vertexCount()), se(cage.vertexCount());
    double sum = 0.0;
    std::size_t largest = 0;
    for (std::size_t v = 0; v < mean.size(); ++v) {
      mean[v] = r.sum[v] / n;
      const double var = std::max(0.0, r.sumSquares[v] / n - mean[v] * mean[v]);
      se[v] = std::sqrt(var / std::max(1.0, n - 1.0));
      sum += mean[v];
      if (mean[v] > mean[largest]) largest = v;
    }
    out["points"].push_back({{"x", {x.x, x.y, x.z}},
                             {"mean_steps", double(r.steps) / double(walks)},
                             {"max_steps", r.maxSteps},
                             {"unfinished", r.unfinished},
                             {"w", mean},
                             {"stderr", se}});
    std::fprintf(stderr, "point %zu (%g, %g, %g): %lld walks, %.1f steps on average (max %d, %lld unfinished); "
                 "largest w_%zu = %.5f +- %.5f; sum %.6f\n",
                 p, x.x, x.y, x.z, (long long)r.finished, double(r.steps) / double(walks), r.maxSteps,
                 (long long)r.unfinished, largest, mean[largest], se[largest], sum);
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_wos", run, argc, argv); }
