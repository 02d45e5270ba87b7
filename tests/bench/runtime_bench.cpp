// cagebake_bench_runtime [--data DIR] [--bakes DIR] [--resolution N] [--repeat N] [--max-influences K]
//                        [--models Ogre,ManHead,...] [--open-only]
//
// --open-only: opening the bakes only (docs/runtime.md "Where the time goes"): for 1 and 2
// threads, best of N, wall and CPU seconds of HarmonicBakeFile::open (with its read / checksum /
// table split) against the previous reader measured in the same run (io::File, trees kept;
// runtime_baseline.h, reading only), and the whole `cagebake bind BAKE MODEL` process (wall).
//
// The harmonic runtime on the four QMVC models (Ogre, ManHead, SpikyBox, WireSphere): each
// cage is baked once with the real CLI (`cagebake bake CAGE --resolution 128`, kept in the
// bakes directory and reused), then the model is bound from the bake and deformed by its
// *_Cage_Deformed.obj. One table: workload, model, threads, vertices, seconds (best of N),
// vertices per second and the speed-up over the naive baseline measured in the same run
// (runtime_baseline.h: per-vertex std::map of weights, uncached OpenVDB getValue, scalar, one
// thread). Below it: memory per bound vertex and the largest weight difference to the
// baseline. Not registered with ctest (conventions.md, "Benchmarks").
#include <malloc.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/deformer.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "runtime_baseline.h"

#ifndef CAGEBAKE_BENCH_DATA_DIR
#define CAGEBAKE_BENCH_DATA_DIR "."
#endif
#ifndef CAGEBAKE_BENCH_BAKE_DIR
#define CAGEBAKE_BENCH_BAKE_DIR "."
#endif
#ifndef CAGEBAKE_BIN
#define CAGEBAKE_BIN "cagebake"
#endif
#ifndef CAGEBAKE_BENCH_BUILD_TYPE
#define CAGEBAKE_BENCH_BUILD_TYPE "unknown"
#endif

namespace {

using namespace cagebake;

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double cagebake_bench_now() { return now(); }  // for scopes where `now` names a variable

double bestOf(int repeat, const std::function<void()>& f) {
  double best = HUGE_VAL;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now();
    f();
    best = std::min(best, now() - t0);
  }
  return best;
}

struct Row {
  std::string workload, model;
  int threads;
  std::size_t vertices;
  double seconds;
  double baselineSeconds;  // of the same model's baseline (same work), 0: none
};

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::size_t heapBytes() { return mallinfo2().uordblks; }

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Best wall and CPU seconds of `repeat` runs (each minimum on its own).
struct Timing {
  double wall = HUGE_VAL, cpu = HUGE_VAL;
};
Timing timeBest(int repeat, const std::function<void()>& f) {
  Timing t;
  for (int r = 0; r < repeat; ++r) {
    const double w0 = now(), c0 = cpuSeconds();
    f();
    t.wall = std::min(t.wall, now() - w0);
    t.cpu = std::min(t.cpu, cpuSeconds() - c0);
  }
  return t;
}

// Opening only (--open-only).
void benchOpen(const std::string& name, const std::string& bakePath, const std::string& modelPath, int repeat) {
  std::printf("%-10s %-52s %7s %9s %9s %9s %9s %9s\n", "model", "open", "threads", "wall s", "CPU s", "read s",
              "checks s", "table s");
  for (int threads : {1, 2}) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    BakeFileStats stats;
    double bestWall = HUGE_VAL;
    const Timing fresh = timeBest(repeat, [&] {
      const double t0 = cagebake_bench_now();
      const HarmonicBakeFile bake = HarmonicBakeFile::open(bakePath);
      if (cagebake_bench_now() - t0 < bestWall) {
        bestWall = cagebake_bench_now() - t0;
        stats = bake.stats();
      }
    });
    std::printf("%-10s %-52s %7d %9.3f %9.3f %9.3f %9.3f %9.3f\n", name.c_str(), "HarmonicBakeFile::open (memory reader)",
                threads, fresh.wall, fresh.cpu, stats.secondsRead, stats.secondsChecksum, stats.secondsTable);
    const Timing old = timeBest(repeat, [&] { bench::ioFileReadGrids(bakePath); });
    std::printf("%-10s %-52s %7d %9.3f %9.3f %9s %9s %9s\n", name.c_str(),
                "baseline: io::File readers, trees kept (read only)", threads, old.wall, old.cpu, "", "", "");
    const std::string cmd = quoted(CAGEBAKE_BIN) + " bind " + quoted(bakePath) + " " + quoted(modelPath) +
                            " -o /tmp/cagebake_bench_open.cbw --quiet --threads " + std::to_string(threads);
    const Timing cli = timeBest(repeat, [&] {
      if (std::system(cmd.c_str()) != 0) throw std::runtime_error("bind failed: " + cmd);
    });
    std::printf("%-10s %-52s %7d %9.3f %9s %9s %9s %9s\n", name.c_str(), "`cagebake bind BAKE MODEL` process (wall)",
                threads, cli.wall, "", "", "", "");
  }
  std::remove("/tmp/cagebake_bench_open.cbw");
}

std::size_t csrBytes(const SparseRows& w) {
  return w.offsets.size() * sizeof(std::uint64_t) + w.columns.size() * sizeof(std::uint32_t) + w.values.size() * sizeof(double);
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--data DIR] [--bakes DIR] [--resolution N] [--repeat N] [--max-influences K]\n"
               "          [--models Ogre,ManHead,SpikyBox,WireSphere] [--open-only]\n"
               "  --data   the QMVC models (default %s)\n"
               "  --bakes  where the bakes are kept; missing ones are made with %s (default %s)\n",
               argv0, CAGEBAKE_BENCH_DATA_DIR, CAGEBAKE_BIN, CAGEBAKE_BENCH_BAKE_DIR);
  return 64;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = CAGEBAKE_BENCH_DATA_DIR, bakes = CAGEBAKE_BENCH_BAKE_DIR;
  int resolution = 128, repeat = 5, maxInfluences = 16;
  bool openOnly = false;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--open-only") {
      openOnly = true;
      continue;
    }
    if (i + 1 >= argc) return usage(argv[0]);
    if (a == "--models") {
      only = "," + std::string(argv[++i]) + ",";
      continue;
    }
    if (a == "--data") data = argv[++i];
    else if (a == "--bakes") bakes = argv[++i];
    else if (a == "--resolution") resolution = std::atoi(argv[++i]);
    else if (a == "--repeat") repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--max-influences") maxInfluences = std::atoi(argv[++i]);
    else return usage(argv[0]);
  }
  const char* models[] = {"Ogre", "ManHead", "SpikyBox", "WireSphere"};
  std::vector<Row> rows;
  std::vector<std::string> notes;
  try {
    if (std::system(("mkdir -p " + quoted(bakes)).c_str()) != 0) throw std::runtime_error("cannot create " + bakes);
    for (const char* name : models) {
      if (!only.empty() && only.find("," + std::string(name) + ",") == std::string::npos) continue;
      const std::string cagePath = data + "/" + name + "_Cage.obj", modelPath = data + "/" + name + ".obj";
      const std::string posedPath = data + "/" + name + "_Cage_Deformed.obj";
      if (!exists(cagePath) || !exists(modelPath) || !exists(posedPath)) {
        std::fprintf(stderr, "skipping %s: not found under %s\n", name, data.c_str());
        continue;
      }
      const std::string bakePath = bakes + "/" + name + "_" + std::to_string(resolution) + ".vdb";
      if (!exists(bakePath)) {
        std::fprintf(stderr, "baking %s at resolution %d -> %s\n", name, resolution, bakePath.c_str());
        const std::string cmd = quoted(CAGEBAKE_BIN) + " bake " + quoted(cagePath) + " -o " + quoted(bakePath) +
                                " --resolution " + std::to_string(resolution) + " --quiet";
        if (std::system(cmd.c_str()) != 0) throw std::runtime_error("bake failed: " + cmd);
      }
      if (openOnly) {
        benchOpen(name, bakePath, modelPath, repeat);
        continue;
      }
      const PolygonMesh model = readMesh(modelPath);
      const std::vector<Vec3> posed = readMesh(posedPath).points;
      const std::size_t P = model.points.size();

      double openSeconds = HUGE_VAL;
      for (int r = 0; r < std::min(repeat, 3); ++r) {
        const double t0 = now();
        HarmonicBakeFile::open(bakePath);
        openSeconds = std::min(openSeconds, now() - t0);
      }
      HarmonicBakeFile::OpenOptions keep;
      keep.keepGrids = true;
      const HarmonicBakeFile bake = HarmonicBakeFile::open(bakePath, keep);
      if (posed.size() != bake.vertexCount()) throw std::runtime_error(posedPath + ": not the cage's vertex count");

      // Baselines: one thread, once (they are slow).
      bench::NaiveWeights naive;
      std::vector<Vec3> out;
      double naiveBindSeconds = 0.0, naiveDeformSeconds = 0.0;
      std::size_t naiveBytes = 0;
      {
        const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        const std::size_t heap0 = heapBytes();
        naiveBindSeconds = now();
        naive = bench::naiveBind(bake, model.points, maxInfluences);
        naiveBindSeconds = now() - naiveBindSeconds;
        naiveBytes = heapBytes() - heap0;
        naiveDeformSeconds = bestOf(std::min(repeat, 3), [&] {
          bench::naiveDeform(naive, model.points, bake.metadata().cageVertices, posed, out);
        });
      }

      HarmonicBindOptions options;
      options.maxInfluences = maxInfluences;
      BoundWeights bound;
      HarmonicBindReport report;
      for (int threads : {1, 2}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        const double s = bestOf(repeat, [&] { bound = bindHarmonic(bake, model, options, &report); });
        rows.push_back({"bind, max influences " + std::to_string(maxInfluences), name, threads, P, s, naiveBindSeconds});
      }
      const Deformer deformer(bound);
      for (int threads : {1, 2}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        const double s = bestOf(repeat * 10, [&] { deformer.deform(posed, out); });
        rows.push_back({"deform, max influences " + std::to_string(maxInfluences), name, threads, P, s, naiveDeformSeconds});
      }
      HarmonicBindOptions all;
      BoundWeights boundAll;
      {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        const double s = bestOf(repeat, [&] { boundAll = bindHarmonic(bake, model, all); });
        rows.push_back({"bind, all influences", name, 2, P, s, 0.0});
        const Deformer deformerAll(boundAll);
        const double d = bestOf(repeat * 10, [&] { deformerAll.deform(posed, out); });
        rows.push_back({"deform, all influences", name, 2, P, d, 0.0});
      }
      std::vector<double> dense;
      for (int threads : {1, 2}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        const double s = bestOf(repeat, [&] { bench::accessorSample(bake, model.points, dense); });
        rows.push_back({"sample only, OpenVDB cached accessors", name, threads, P, s, 0.0});
      }
      {
        std::vector<double> row(bake.vertexCount());
        const double s = bestOf(repeat, [&] {
          for (const Vec3& x : model.points) sampleBakeWeights(bake.samples(), x, row.data());
        });
        rows.push_back({"sample only, flat table (serial loop)", name, 1, P, s, 0.0});
      }

      // Agreement with the baseline at inside points (K largest of the same trilinear values).
      double maxDiff = 0.0;
      for (std::size_t p = 0; p < P; ++p) {
        if (bound.pointFlags[p] & kPointExtended) continue;
        for (auto k = bound.vertexWeights.offsets[p]; k < bound.vertexWeights.offsets[p + 1]; ++k) {
          const auto it = naive[p].find(bound.vertexWeights.columns[k]);
          maxDiff = std::max(maxDiff, std::fabs(bound.vertexWeights.values[k] - (it == naive[p].end() ? 0.0 : it->second)));
        }
      }
      const WeightChecks checksK = checkWeights(bound), checksAll = checkWeights(boundAll);
      char buf[1024];
      std::snprintf(buf, sizeof buf,
                    "%-10s %zu vertices, %zu cage vertices; open %.3f s (%.3f read incl. %.3f CPU s of checksums, "
                    "%.3f table; %zu samples, %.1f MB table, stored max |sum w - 1| %.1e); %zu outside, %zu near the "
                    "surface, %zu classified exactly; linear error / diagonal at inside vertices %.1e (all "
                    "influences), %.1e (K=%d); max |sum w - 1| %.1e; bytes per bound vertex: %.1f (K=%d CSR), %.1f "
                    "(all, %.1f weights/vertex), %.1f (std::map baseline, heap); max |w - w_baseline| %.1e",
                    name, P, bake.vertexCount(), openSeconds, bake.stats().secondsRead, bake.stats().secondsChecksum,
                    bake.stats().secondsTable, bake.stats().valuedSamples, double(bake.samples().bytes()) / 1e6,
                    bake.stats().maxSampleUnityError, report.outside, report.nearSurface, report.exactTests,
                    checksAll.maxLinearErrorUnextended, checksK.maxLinearErrorUnextended, maxInfluences,
                    std::max(checksAll.maxUnityError, checksK.maxUnityError),
                    double(csrBytes(bound.vertexWeights)) / double(P), maxInfluences,
                    double(csrBytes(boundAll.vertexWeights)) / double(P),
                    double(boundAll.vertexWeights.nonZeros()) / double(P), double(naiveBytes) / double(P), maxDiff);
      notes.push_back(buf);
      rows.push_back({"bind, naive baseline", name, 1, P, naiveBindSeconds, naiveBindSeconds});
      rows.push_back({"deform, naive baseline", name, 1, P, naiveDeformSeconds, naiveDeformSeconds});
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "cagebake_bench_runtime: %s: %s\n", e.file().c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cagebake_bench_runtime: %s\n", e.what());
    return 1;
  }
  if (openOnly) return 0;
  std::printf("cagebake_bench_runtime: resolution %d bakes, best of %d (deform: %d), %s build\n\n", resolution, repeat,
              repeat * 10, CAGEBAKE_BENCH_BUILD_TYPE);
  std::printf("%-40s %-10s %7s %8s %11s %13s %12s\n", "workload", "model", "threads", "vertices", "seconds",
              "vertices/s", "vs baseline");
  std::printf("%s\n", std::string(106, '-').c_str());
  for (const Row& r : rows) {
    char speedup[32] = "";
    if (r.baselineSeconds > 0) std::snprintf(speedup, sizeof speedup, "%.1fx", r.baselineSeconds / r.seconds);
    std::printf("%-40s %-10s %7d %8zu %11.6f %13.4e %12s\n", r.workload.c_str(), r.model.c_str(), r.threads, r.vertices,
                r.seconds, double(r.vertices) / r.seconds, speedup);
  }
  std::printf("\n");
  for (const std::string& n : notes) std::printf("%s\n", n.c_str());
  return 0;
}
