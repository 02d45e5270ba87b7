// Positive mean value coordinates beside mean value coordinates on the QMVC models
// (docs/coordinates.md "Positive mean value coordinates"): wall and CPU seconds of each on the
// same points in one run, rays and leaves, the a-posteriori error bound, the error against a
// finer sampling (the reference), how far PMVC is from MVC, and the linear precision PMVC loses.
// Built by default, not registered with ctest.
// Run: build/bin/cagebake_bench_pmvc [--threads N] [--samples S] [--reference R] [--repeat K] [MODEL...]
//   (MODEL: Ogre, ManHead, SpikyBox, WireSphere; default Ogre)
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cagebake/bake/mean_value.h"
#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/grids/mesh_io.h"

using namespace cagebake;

namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Timing {
  double wallMin = 1e300, wallMax = 0.0, cpuMin = 1e300;
};

template <class F>
Timing time(int repeat, F&& f) {
  Timing t;
  for (int r = 0; r < repeat; ++r) {
    const double w0 = now(), c0 = cpuSeconds();
    f();
    const double w = now() - w0, c = cpuSeconds() - c0;
    t.wallMin = std::min(t.wallMin, w);
    t.wallMax = std::max(t.wallMax, w);
    t.cpuMin = std::min(t.cpuMin, c);
  }
  return t;
}

double maxRowL1(const std::vector<double>& a, const std::vector<double>& b, std::size_t nv) {
  double worst = 0.0;
  for (std::size_t p = 0; p * nv < a.size(); ++p) {
    double s = 0.0;
    for (std::size_t j = 0; j < nv; ++j) s += std::abs(a[p * nv + j] - b[p * nv + j]);
    worst = std::max(worst, s);
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, repeat = 3;
  std::uint32_t samples = PositiveMeanValueCoordinates::kDefaultSamples, reference = 1u << 22;
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--samples" && i + 1 < argc) samples = std::uint32_t(std::atol(argv[++i]));
    else if (a == "--reference" && i + 1 < argc) reference = std::uint32_t(std::atol(argv[++i]));
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else models.push_back(a);
  }
  if (models.empty()) models = {"Ogre"};
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  const std::string dir = CAGEBAKE_BENCH_DATA_DIR;
  std::printf("threads %d, samples %u, reference %u, repeat %d (min and max wall over repeats)\n", threads, samples,
              reference, repeat);
  std::printf("%-10s %7s %6s | %-22s %8s | %-22s %8s | %8s %7s %9s %9s %9s %9s %9s\n", "model", "points", "V", "mvc wall s",
              "cpu s", "pmvc wall s", "cpu s", "rays/pt", "leaves", "bound", "err ref", "|p-m|_1", "lin mvc", "lin pmvc");
  for (const std::string& name : models) {
    const Cage cage = loadCage(dir + "/" + name + "_Cage.obj");
    const std::vector<Vec3> points = readMesh(dir + "/" + name + ".obj").points;
    const std::size_t nv = cage.vertexCount();
    std::vector<double> mvc;
    const Timing tm = time(repeat, [&] { mvc = MeanValueCoordinates(cage).evaluate(points); });
    PositiveMeanValueCoordinates::Result pmvc;
    const Timing tp = time(repeat, [&] { pmvc = PositiveMeanValueCoordinates(cage, samples).evaluate(points); });
    const PositiveMeanValueCoordinates::Result ref = PositiveMeanValueCoordinates(cage, reference).evaluate(points);
    double linM = 0.0, linP = 0.0;
    for (std::size_t p = 0; p < points.size(); ++p) {
      Vec3 sm{}, sp{};
      for (std::size_t j = 0; j < nv; ++j) {
        sm = sm + mvc[p * nv + j] * cage.vertices[j];
        sp = sp + pmvc.lambda[p * nv + j] * cage.vertices[j];
      }
      linM = std::max(linM, norm(sm - points[p]) / cage.diagonal);
      linP = std::max(linP, norm(sp - points[p]) / cage.diagonal);
    }
    std::printf("%-10s %7zu %6zu | %9.3f - %-10.3f %8.3f | %9.3f - %-10.3f %8.3f | %8.1f %7.2f %9.2e %9.2e %9.2e %9.2e %9.2e\n",
                name.c_str(), points.size(), nv, tm.wallMin, tm.wallMax, tm.cpuMin, tp.wallMin, tp.wallMax, tp.cpuMin,
                double(pmvc.rays) / double(points.size()), double(pmvc.leaves) / double(points.size()), pmvc.maxErrorBound,
                maxRowL1(pmvc.lambda, ref.lambda, nv), maxRowL1(pmvc.lambda, mvc, nv), linM, linP);
  }
  return 0;
}
