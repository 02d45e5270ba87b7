// cagebake_bench_adaptive_runtime [--box N] [--points M] [--repeat R] [--out FILE]
//
// Opening and sampling an adaptive (version-2) bake (docs/runtime.md "Adaptive bakes"): a
// synthetic 3-level graded layout over a box of N fine voxels (tests/support/
// synthetic_adaptive_bake.h; default N = 152: ~1.1 M stored samples over the levels) with 16
// "vertices" (an octagonal prism cage) holding linear data, written once, then
//   open      HarmonicBakeFile::open (read + checksums + tables), best and range of R
//   sample    sampleBakeWeights at M random points in the box (all levels), TBB over points
//   sample0   the same at M points of the level-0 band only, and the version-1 path on the same
//             level-0 table (coarse levels removed: the baseline, measured in the same run)
//   bind      bindHarmonicPoints of M points >= 3 voxels inside the prism (deep: the runtime rule)
// Wall seconds best and worst of R, and the best CPU seconds (all threads).
// and the largest |sample - f_v(x)| over the sampled points (must be float rounding).
// Not registered with ctest (conventions.md "Benchmarks").
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <random>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "bench_main.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "synthetic_adaptive_bake.h"

namespace {

using namespace cagebake;

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double cpuNow() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Timing {
  double best = HUGE_VAL, worst = 0.0, cpuBest = HUGE_VAL;  // wall; CPU of all threads
};

Timing timeIt(int repeat, const std::function<void()>& f) {
  Timing t;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now(), c0 = cpuNow();
    f();
    const double s = now() - t0;
    t.best = std::min(t.best, s);
    t.worst = std::max(t.worst, s);
    t.cpuBest = std::min(t.cpuBest, cpuNow() - c0);
  }
  return t;
}

// Samples every point, returns max |sample - f_v(x)|.
double sampleAll(const BakeSamples& s, const testing::SyntheticAdaptiveBake* b, const std::vector<Vec3>& points) {
  const std::size_t V = s.vertexCount;
  std::vector<double> worst(points.size() / 4096 + 1, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, worst.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<double> out(V);
    for (std::size_t c = r.begin(); c != r.end(); ++c)
      for (std::size_t p = c * 4096; p < std::min(points.size(), (c + 1) * 4096); ++p) {
        sampleBakeWeights(s, points[p], out.data());
        if (!b) continue;
        for (std::size_t v = 0; v < V; ++v) {
          const auto& k = b->linear[v];
          worst[c] = std::max(worst[c], std::fabs(out[v] - (k[0] + k[1] * points[p].x + k[2] * points[p].y + k[3] * points[p].z)));
        }
      }
  });
  return *std::max_element(worst.begin(), worst.end());
}

int run(int argc, char** argv) {
  int box = 152, repeat = 5;
  std::size_t pointCount = 1000000;
  std::string out = "adaptive_bench.vdb";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--box" && i + 1 < argc) box = std::atoi(argv[++i]);
    else if (a == "--points" && i + 1 < argc) pointCount = std::size_t(std::atoll(argv[++i]));
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else {
      std::fprintf(stderr, "usage: cagebake_bench_adaptive_runtime [--box N] [--points M] [--repeat R] [--out FILE]\n");
      return 64;
    }
  }
  testing::SyntheticAdaptiveSpec spec;
  spec.boxCells = box - box % 4;
  spec.prism = true;
  spec.islands = false;
  double t0 = now();
  const testing::SyntheticAdaptiveBake b = testing::makeSyntheticAdaptiveBake(spec);
  const double secondsLayout = now() - t0;
  t0 = now();
  b.write(out);
  const double secondsWrite = now() - t0;
  struct stat st {};
  ::stat(out.c_str(), &st);
  std::printf("adaptive bake: box %d fine voxels, %d levels, %zu vertices, threads %d\n", spec.boxCells, spec.levels,
              b.vertexCount(), tbb::this_task_arena::max_concurrency());
  for (int l = 0; l < spec.levels; ++l)
    std::printf("  level %d: %zu stored samples, %zu leaf cells\n", l, b.levels[std::size_t(l)].nodes.size(),
                b.levels[std::size_t(l)].leaves.size());
  std::printf("  total %zu stored samples; file %.1f MB; layout %.2f s, write %.2f s (not timed below)\n\n",
              b.storedSamples(), double(st.st_size) / 1e6, secondsLayout, secondsWrite);

  HarmonicBakeFile file = HarmonicBakeFile::open(out);
  const Timing open = timeIt(repeat, [&] { file = HarmonicBakeFile::open(out); });
  const BakeSamples& s = file.samples();

  std::mt19937_64 rng(1);
  const double a = spec.margin, e = spec.margin + spec.boxCells, h = spec.voxelSize;
  const auto world = [&](double i, double j, double k) { return spec.origin + h * Vec3{i, j, k}; };
  std::uniform_real_distribution<double> inBox(a, e), deep(a + 3, e - 3), band(0.0, 3.5), side(0, 1);
  std::vector<Vec3> all(pointCount), fine(pointCount), deepPoints(pointCount);
  const Vec3 centre = world(0.5 * (a + e), 0.5 * (a + e), 0.5 * (a + e));
  for (std::size_t p = 0; p < pointCount; ++p) {
    all[p] = world(inBox(rng), inBox(rng), inBox(rng));
    double u[3] = {inBox(rng), inBox(rng), inBox(rng)};
    const int axis = int(p % 3);
    u[axis] = side(rng) < 0.5 ? a + band(rng) : e - band(rng);  // within the level-0 band
    fine[p] = world(u[0], u[1], u[2]);
    // Deep: >= 3 voxels inside the prism (its inscribed cylinder, radius half the box side).
    do {
      deepPoints[p] = world(deep(rng), deep(rng), deep(rng));
    } while (std::hypot(deepPoints[p].x - centre.x, deepPoints[p].y - centre.y) > h * (0.5 * spec.boxCells - 3));
  }
  std::vector<std::size_t> perLevel(std::size_t(spec.levels), 0);
  for (std::size_t p = 0; p < pointCount; ++p) {
    const int l = bakeSampleLevel(s, all[p]);
    if (l >= 0) ++perLevel[std::size_t(l)];
  }
  double errAll = 0.0, errFine = 0.0;
  const Timing sample = timeIt(repeat, [&] { errAll = sampleAll(s, nullptr, all); });
  errAll = sampleAll(s, &b, all);
  const Timing sample0 = timeIt(repeat, [&] { sampleAll(s, nullptr, fine); });
  errFine = sampleAll(s, &b, fine);
  BakeSamples v1 = s;  // the same level-0 table on the version-1 path
  v1.coarseLevels.clear();
  const Timing sample0v1 = timeIt(repeat, [&] { sampleAll(v1, nullptr, fine); });
  HarmonicBindOptions options;
  HarmonicBindReport report;
  const Timing bind = timeIt(repeat, [&] { bindHarmonicPoints(file, deepPoints, options, &report); });

  const auto row = [&](const char* what, const Timing& t, std::size_t n) {
    std::printf("%-44s %9.3f %9.3f %9.3f %12.2f\n", what, t.best, t.worst, t.cpuBest, n ? double(n) / t.best / 1e6 : 0.0);
  };
  std::printf("%-44s %9s %9s %9s %12s\n", "workload", "best s", "worst s", "CPU s", "Mpoints/s");
  row("open (HarmonicBakeFile::open)", open, 0);
  row("sample, random points in the box", sample, pointCount);
  row("sample, level-0 band points", sample0, pointCount);
  row("  baseline: version-1 path, same table", sample0v1, pointCount);
  row("bind, points >= 3 voxels inside", bind, pointCount);
  std::printf("\nopen: read %.3f s (checksums %.3f s CPU), table %.3f s; table %.1f MB (coarse levels %.1f MB)\n",
              file.stats().secondsRead, file.stats().secondsChecksum, file.stats().secondsTable, double(s.bytes()) / 1e6,
              double(s.coarseBytes()) / 1e6);
  std::printf("random points by level picked:");
  for (int l = 0; l < spec.levels; ++l) std::printf(" %d: %zu", l, perLevel[std::size_t(l)]);
  std::printf("\nmax |sample - f_v(x)|: %.2e (box), %.2e (band); bind: %zu outside, %zu near the surface\n", errAll, errFine,
              report.outside, report.nearSurface);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_bench_adaptive_runtime", run, argc, argv); }
