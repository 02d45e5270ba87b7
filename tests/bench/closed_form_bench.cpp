// cagebake_bench_closed_form [DATA_DIR] [--repeat N]
//
// Times the closed-form coordinates on the Ogre model of the QMVC data set (cage
// Ogre_Cage.obj, 118 vertices / 232 triangles after triangulation; model Ogre.obj, 26,155
// points) and prints one table: workload, threads, points, seconds (best of N repeats),
// point-triangle pairs per second and the speed-up over the scalar baseline measured in
// the same run. The baselines (baseline_mvc.h, baseline_green.h) are slow, so they are
// timed on a deterministic subset (every 16th model point) and their pairs/s comes from
// that subset. Below the table: the max abs difference between the optimized and the
// baseline coordinates on that subset (printed, not asserted).
//
// Not registered with ctest (conventions.md, "Benchmarks").
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "baseline_green.h"
#include "baseline_mvc.h"
#include "bench_main.h"
#include "cagebake/bake/green.h"
#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"

#ifndef CAGEBAKE_BENCH_DATA_DIR
#define CAGEBAKE_BENCH_DATA_DIR "."
#endif
#ifndef CAGEBAKE_BENCH_BUILD_TYPE
#define CAGEBAKE_BENCH_BUILD_TYPE "unknown"
#endif

namespace {

using namespace cagebake;

constexpr std::size_t kBaselineStride = 16;

// Best wall time of `repeat` calls of f, in seconds.
double bestOf(int repeat, const std::function<void()>& f) {
  double best = HUGE_VAL;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
  }
  return best;
}

struct Row {
  std::string workload;
  int threads;
  std::size_t points;
  double seconds;
  double pairsPerSecond;
  double baselinePairsPerSecond;  // of the same method's baseline
};

void printTable(const std::vector<Row>& rows) {
  std::printf("%-40s %7s %7s %11s %13s %12s\n", "workload", "threads", "points", "seconds", "pairs/s", "vs baseline");
  std::printf("%-40s %7s %7s %11s %13s %12s\n", std::string(40, '-').c_str(), "-------", "-------", "-----------",
              "-------------", "------------");
  for (const Row& r : rows)
    std::printf("%-40s %7d %7zu %11.6f %13.4e %11.1fx\n", r.workload.c_str(), r.threads, r.points, r.seconds,
                r.pairsPerSecond, r.pairsPerSecond / r.baselinePairsPerSecond);
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [DATA_DIR] [--repeat N]\n  DATA_DIR defaults to %s\n", argv0, CAGEBAKE_BENCH_DATA_DIR);
  return 64;
}

int run(int argc, char** argv) {
  std::string dataDir = CAGEBAKE_BENCH_DATA_DIR;
  int repeat = 3;
  bool haveDir = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      usage(argv[0]);
      return 0;
    }
    if (a == "--repeat") {
      if (k + 1 >= argc) return usage(argv[0]);
      char* end = nullptr;
      const long n = std::strtol(argv[++k], &end, 10);
      if (*end != '\0' || n < 1 || n > 1000) return usage(argv[0]);
      repeat = int(n);
    } else if (!a.empty() && a[0] == '-') {
      return usage(argv[0]);
    } else if (!haveDir) {
      dataDir = a;
      haveDir = true;
    } else {
      return usage(argv[0]);
    }
  }

  const Cage cage = loadCage(dataDir + "/Ogre_Cage.obj");
  const std::vector<Vec3> points = readMesh(dataDir + "/Ogre.obj").points;
  std::vector<Vec3> subset;
  for (std::size_t p = 0; p < points.size(); p += kBaselineStride) subset.push_back(points[p]);
  const std::size_t nv = cage.vertexCount(), nt = cage.triangleCount();

  std::printf("cagebake closed-form coordinates benchmark\n");
  std::printf("hardware_concurrency: %u   build type: %s   repeats: %d (best of)\n",
              std::thread::hardware_concurrency(), CAGEBAKE_BENCH_BUILD_TYPE, repeat);
  std::printf("cage: %s/Ogre_Cage.obj  %zu vertices, %zu triangles\n", dataDir.c_str(), nv, nt);
  std::printf("model: %s/Ogre.obj  %zu points; baselines on every %zuth point (%zu points)\n", dataDir.c_str(),
              points.size(), kBaselineStride, subset.size());
  std::printf("pairs = points x triangles\n\n");

  std::vector<Row> rows;
  auto pairsPerSecond = [&](std::size_t n, double s) { return double(n) * double(nt) / s; };

  // --- Mean value coordinates ---
  const MeanValueCoordinates mvc(cage);
  std::vector<double> mvcOpt[2];
  double mvcSeconds[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    mvcSeconds[threads - 1] = bestOf(repeat, [&] { mvcOpt[threads - 1] = mvc.evaluate(points); });
  }
  const bench::BaselineMeanValue mvcBase(cage);
  std::vector<double> mvcRef(subset.size() * nv);
  double mvcBaseSeconds;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    mvcBaseSeconds = bestOf(repeat, [&] {
      for (std::size_t p = 0; p < subset.size(); ++p) mvcBase.evaluate(subset[p], mvcRef.data() + p * nv);
    });
  }
  const double mvcBasePps = pairsPerSecond(subset.size(), mvcBaseSeconds);
  for (int threads = 1; threads <= 2; ++threads)
    rows.push_back({"MVC optimized", threads, points.size(), mvcSeconds[threads - 1],
                    pairsPerSecond(points.size(), mvcSeconds[threads - 1]), mvcBasePps});
  rows.push_back({"MVC scalar baseline (every 16th point)", 1, subset.size(), mvcBaseSeconds, mvcBasePps, mvcBasePps});

  // --- Green coordinates ---
  const GreenCoordinates green(cage);
  GreenCoordinates::Result greenOpt[2];
  double greenSeconds[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    greenSeconds[threads - 1] = bestOf(repeat, [&] { greenOpt[threads - 1] = green.evaluate(points); });
  }
  const bench::BaselineGreen greenBase(cage);
  std::vector<double> omegaRef(subset.size() * nv), psiRef(subset.size() * nt);
  double greenBaseSeconds;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    greenBaseSeconds = bestOf(repeat, [&] {
      for (std::size_t p = 0; p < subset.size(); ++p)
        greenBase.evaluate(subset[p], omegaRef.data() + p * nv, psiRef.data() + p * nt);
    });
  }
  const double greenBasePps = pairsPerSecond(subset.size(), greenBaseSeconds);
  for (int threads = 1; threads <= 2; ++threads)
    rows.push_back({"Green optimized", threads, points.size(), greenSeconds[threads - 1],
                    pairsPerSecond(points.size(), greenSeconds[threads - 1]), greenBasePps});
  rows.push_back(
      {"Green scalar baseline (every 16th point)", 1, subset.size(), greenBaseSeconds, greenBasePps, greenBasePps});

  printTable(rows);

  // --- Verification (printed, not asserted) ---
  // "Interior" = the points the optimized Green code classifies Inside (not within
  // kNearSurface * diagonal of the cage, winding number 1): there the baseline's plain
  // boundary integrals are the coordinates.
  const GreenCoordinates::Result& g = greenOpt[0];
  std::size_t interior = 0, nonFinite = 0, omegaWorst = 0;
  double mvcAll = 0.0, mvcInterior = 0.0, omegaDiff = 0.0, psiDiff = 0.0;
  double mvcLinOpt = 0.0, mvcLinBase = 0.0, greenLinOpt = 0.0, greenLinBase = 0.0;
  for (std::size_t s = 0; s < subset.size(); ++s) {
    const std::size_t p = s * kBaselineStride;
    const bool inside = g.kinds[p] == PointKind::Inside;
    interior += inside;
    Vec3 sumOpt, sumBase;
    for (std::size_t i = 0; i < nv; ++i) {
      const double a = mvcOpt[0][p * nv + i], b = mvcRef[s * nv + i];
      if (!std::isfinite(b)) ++nonFinite;
      const double d = std::abs(a - b);
      mvcAll = std::max(mvcAll, d);
      if (inside) mvcInterior = std::max(mvcInterior, d);
      sumOpt += a * cage.vertices[i];
      sumBase += b * cage.vertices[i];
    }
    mvcLinOpt = std::max(mvcLinOpt, norm(sumOpt - subset[s]) / cage.diagonal);
    mvcLinBase = std::max(mvcLinBase, norm(sumBase - subset[s]) / cage.diagonal);
    if (!inside) continue;
    Vec3 gOpt, gBase;
    for (std::size_t i = 0; i < nv; ++i) {
      const double a = g.omega[p * nv + i], b = omegaRef[s * nv + i];
      if (!std::isfinite(b)) ++nonFinite;
      if (std::abs(a - b) > omegaDiff) {
        omegaDiff = std::abs(a - b);
        omegaWorst = s;
      }
      gOpt += a * cage.vertices[i];
      gBase += b * cage.vertices[i];
    }
    for (std::size_t j = 0; j < nt; ++j) {
      const double a = g.psi[p * nt + j], b = psiRef[s * nt + j];
      if (!std::isfinite(b)) ++nonFinite;
      psiDiff = std::max(psiDiff, std::abs(a - b));
      gOpt += a * cage.normals[j];
      gBase += b * cage.normals[j];
    }
    greenLinOpt = std::max(greenLinOpt, norm(gOpt - subset[s]) / cage.diagonal);
    greenLinBase = std::max(greenLinBase, norm(gBase - subset[s]) / cage.diagonal);
  }
  const bool mvcSame = mvcOpt[0] == mvcOpt[1];
  const bool greenSame = g.omega == greenOpt[1].omega && g.psi == greenOpt[1].psi && g.kinds == greenOpt[1].kinds;

  std::printf("\nverification on the baseline subset (%zu points, %zu interior = Green kind Inside):\n", subset.size(),
              interior);
  std::printf("  MVC   max |lambda_opt - lambda_base|: %.3e (all subset points), %.3e (interior)\n", mvcAll, mvcInterior);
  std::printf("  Green max |omega_opt - omega_base|:   %.3e (interior)\n", omegaDiff);
  {
    // Where the worst omega difference sits: Lipman's per-face form divides two small
    // numbers when x is close to the plane of a (distant) face.
    const Vec3& x = subset[omegaWorst];
    double plane = HUGE_VAL, surface = HUGE_VAL;
    std::size_t planeFace = 0;
    for (std::size_t j = 0; j < nt; ++j) {
      const Triangle& t = cage.triangles[j];
      const double h = std::abs(dot(cage.normals[j], x - cage.vertices[t[0]]));
      if (h < plane) {
        plane = h;
        planeFace = j;
      }
      Vec3 bary;
      surface = std::min(surface, norm(closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]],
                                                              cage.vertices[t[2]], bary) - x));
    }
    std::printf("        worst at model point %zu: %.2e diagonal from the plane of triangle %zu, %.2e from the cage\n",
                omegaWorst * kBaselineStride, plane / cage.diagonal, planeFace, surface / cage.diagonal);
  }
  std::printf("  Green max |psi_opt - psi_base|:       %.3e (interior)\n", psiDiff);
  std::printf("  linear reproduction, max |sum - x| / diagonal: MVC opt %.3e, base %.3e; Green opt %.3e, base %.3e\n",
              mvcLinOpt, mvcLinBase, greenLinOpt, greenLinBase);
  std::printf("  non-finite baseline values: %zu; optimized results identical at 1 and 2 threads: MVC %s, Green %s\n",
              nonFinite, mvcSame ? "yes" : "NO", greenSame ? "yes" : "NO");
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_bench_closed_form", run, argc, argv); }
