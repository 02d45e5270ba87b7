// cagebake_bench_harmonic [--quick] [--cages NAME,...] [--no-bakes] [--no-baselines]
//                         [--ours-only] [--vdb-tolerance T,...] [--vdb-api-tolerance T] [--jacobi-128]
//                         [--data DIR]
//
// The harmonic bake benchmark (conventions.md "Benchmarks": built by default, not registered
// with ctest, not run by CI). Prints one table in two parts:
//
// (A) Bakes. The real CLI, `cagebake bake CAGE -o TMP.vdb --resolution N --json --quiet`, run as
//     a subprocess for each cage DIR/qmvc/<NAME>_Cage.obj (Ogre, ManHead, SpikyBox, WireSphere)
//     at N = 64, 128, 256 (--quick: 64, 128), its JSON summary parsed: unknowns and band voxels,
//     iterations (max over blocks), seconds per phase, peak RSS, file size.
//
// (B) Solvers on the Ogre cage, all on the SAME grid and boundary data (our voxelisation, Laplace
//     system and Gibou cut rows, tiny-theta 1e-5 as in the bake), in this process:
//     - ours: MGPCG, blocks of 16 vertices, residual target 1e-9 (the bake's default), at 64 and
//       128 (all vertices) and 256 (16 vertices only: the accuracy reference); and, at 64 and
//       128, the same solver with the damped-Jacobi smoother instead of red-black Gauss-Seidel;
//     - OpenVDB's tools::poisson machinery (PCG + incomplete Cholesky, 7-point stencil,
//       one solve per vertex; openvdb_poisson_baseline.h) at 64 and 128, all vertices, one row
//       per relative tolerance (OpenVDB's test ||r||_inf <= T ||b||_inf; default 1e-8, 1e-10, 1e-11,
//       the latter being where its algebraic error approaches ours, measured), matrix and
//       factorisation built once; and one row (--vdb-api-tolerance, default 1e-10) calling the
//       one-call API tools::poisson::solveWithBoundaryConditions per vertex, which rebuilds
//       them every call (its setup is part of its solve time);
//     - Joshi's scheme: Jacobi sweeps x <- x + D^-1 (b - A x) on the same system until the max
//       change per sweep is < 1e-5, at 64, all vertices, one at a time; and the same sweeps
//       stopped by our rule ||D^-1 r||_inf <= 1e-9 ||D^-1 b||_inf (the change of a sweep is
//       D^-1 r), for the speed-up at an equal stopping test. --jacobi-128: both at 128 too
//       (the second takes minutes).
//     speed-up = baseline solve seconds / our solve seconds for the same vertices. Accuracy: max
//     |w - w_256| over 16 evenly spaced vertices and the interior samples at least 2% of the cage's
//     bounding-box diagonal from the cage, w_256 = our 256 solution interpolated trilinearly at
//     the coarse sample positions (samples whose 8 fine corners are not all unknowns are skipped).
//     Algebraic error: max |w - w_exact| over all unknowns of those 16 vertices, w_exact = our
//     MGPCG to a 1e-12 residual on the system that solver solves. OpenVDB's Laplacian couples every
//     pair of active face neighbours, so a cut between two unknowns (a wall or gap thinner than a
//     voxel) cannot be expressed: its w_exact is that of our system with those segments coupled,
//     which also checks the baseline's rows and signs; the segments are counted and printed.
//
// Exit status: 0; 1 when a bake failed or a solve missed its tolerance (the table is printed
// anyway); 64 usage.
#include <sys/wait.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_main.h"
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/bake/mgpcg.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"
#include "openvdb_poisson_baseline.h"

#ifndef CAGEBAKE_BENCH_DATA_DIR
#define CAGEBAKE_BENCH_DATA_DIR "../shared/data"
#endif
#ifndef CAGEBAKE_BIN
#define CAGEBAKE_BIN "cagebake"
#endif
#ifndef CAGEBAKE_BENCH_BUILD_TYPE
#define CAGEBAKE_BENCH_BUILD_TYPE "unknown"
#endif

namespace {

using namespace cagebake;
using harmonic::BoundaryValues;
using harmonic::LaplaceSystem;

constexpr double kTinyTheta = 1e-5;         // HarmonicBakeOptions::tinyTheta
constexpr double kResidualTarget = 1e-9;    // tolerance 1e-6 x residualFactor 1e-3
constexpr int kBlockLanes = 16;             // HarmonicBakeOptions::blockLanes
constexpr int kKeptVertices = 16;           // vertices kept in memory for the accuracy column
constexpr double kJacobiChange = 1e-5;      // Joshi: stop when the max change per sweep is below this
constexpr int kJacobiCap = 500000;
constexpr double kInteriorDistance = 0.02;  // accuracy measured this far (x diagonal) from the cage
constexpr double kExactTolerance = 1e-12;   // residual target of the "exact" same-system solutions

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------- (A) bakes through the CLI

struct BakeRow {
  std::string cage;
  int resolution = 0;
  bool ok = false;
  std::string failure;  // exit code and the CLI's error line when !ok
  std::int64_t unknowns = 0, band = 0;
  int iterations = 0;
  double seconds[6] = {};  // voxelize system solve band sdf write
  double total = 0.0, wall = 0.0, peakRss = 0.0, fileBytes = 0.0;
};

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

BakeRow runBake(const std::string& cagePath, const std::string& name, int resolution, const std::string& tmpDir) {
  BakeRow row;
  row.cage = name;
  row.resolution = resolution;
  const std::string out = tmpDir + "/bake.vdb", err = tmpDir + "/stderr.txt";
  const std::string cmd = quoted(CAGEBAKE_BIN) + " bake " + quoted(cagePath) + " -o " + quoted(out) + " --resolution " +
                          std::to_string(resolution) + " --json --quiet 2>" + quoted(err);
  const auto t0 = std::chrono::steady_clock::now();
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) {
    row.failure = "popen failed";
    return row;
  }
  std::string text;
  char buffer[65536];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, got);
  const int status = ::pclose(pipe);
  row.wall = secondsSince(t0);
  std::remove(out.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::string errText;
  {
    std::ifstream f(err);
    std::getline(f, errText);
  }
  std::remove(err.c_str());
  if (code != 0) {
    row.failure = "exit " + std::to_string(code) + (errText.empty() ? "" : ": " + errText);
    if (code != 1) return row;  // 1: solved but a check failed; the JSON is still there
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    const nlohmann::json& s = j.at("solver");
    row.unknowns = s.at("voxels").at("unknowns").get<std::int64_t>();
    row.band = s.at("voxels").at("band").get<std::int64_t>();
    row.iterations = s.at("iterations_max").get<int>();
    const char* phases[6] = {"voxelize", "system", "solve", "band", "sdf", "write"};
    for (int p = 0; p < 6; ++p) row.seconds[p] = s.at("seconds").at(phases[p]).get<double>();
    row.total = j.at("seconds_total").get<double>();
    row.peakRss = j.at("peak_rss_bytes").get<double>();
    row.fileBytes = j.at("file_bytes").get<double>();
    row.ok = code == 0;
  } catch (const std::exception& e) {
    if (row.failure.empty()) row.failure = std::string("bad JSON: ") + e.what();
  }
  return row;
}

// ---------------------------------------------------------------- (B) solvers in process

struct Level {
  BakeDomain domain;
  BoundaryValues values;
  LaplaceSystem system;
  double secondsVoxelize = 0.0, secondsSystem = 0.0;
};

Level makeLevel(const Cage& cage, int resolution) {
  Level L;
  L.domain = makeBakeDomain(cage, resolution);
  auto t0 = std::chrono::steady_clock::now();
  CageVoxelization vox = voxelizeCage(cage, L.domain, kTinyTheta);
  L.secondsVoxelize = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  L.system = harmonic::buildLaplaceSystem(vox.system);
  L.secondsSystem = secondsSince(t0);
  L.values = std::move(vox.boundaryValues);
  return L;
}

// The columns `cols` of a boundary-value table, renumbered 0..cols.size()-1.
BoundaryValues selectColumns(const BoundaryValues& v, const std::vector<int>& cols) {
  std::vector<int> to(std::size_t(v.columns), -1);
  for (std::size_t k = 0; k < cols.size(); ++k) to[std::size_t(cols[k])] = int(k);
  BoundaryValues out;
  out.columns = std::int32_t(cols.size());
  std::vector<std::int32_t> c;
  std::vector<double> x;
  for (std::int32_t r = 0; r < v.rows(); ++r) {
    c.clear();
    x.clear();
    for (std::int64_t e = v.rowStart[r]; e < v.rowStart[std::size_t(r) + 1]; ++e)
      if (to[std::size_t(v.column[e])] >= 0) {
        c.push_back(to[std::size_t(v.column[e])]);
        x.push_back(v.value[e]);
      }
    out.addRow(c.data(), x.data(), int(c.size()));
  }
  return out;
}

// Our system with every cut segment between two Unknown samples (a wall or gap thinner than a
// voxel) coupled instead, as OpenVDB's topology-driven Laplacian does: the cut term (weight
// 1/theta) is replaced by a -1 coupling. Used to check the OpenVDB baseline against our solver
// on exactly the system it solves. thinWalls: the number of such segments.
LaplaceSystem coupledLikeOpenVdb(const LaplaceSystem& in, std::int64_t& thinWalls) {
  static const int kOffset[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  LaplaceSystem out = in;
  out.termStart.assign(std::size_t(in.unknownCount) + 1, 0);
  out.termRow.clear();
  out.termWeight.clear();
  thinWalls = 0;
  for (std::int32_t i = 0; i < in.unknownCount; ++i) {
    std::int64_t t = in.termStart[std::size_t(i)];
    std::int32_t x, y, z;
    in.coordinates(i, x, y, z);
    for (int d = 0; d < 6; ++d) {
      if (in.neighbours[std::size_t(i) * 6 + d] >= 0) continue;
      const std::int64_t term = t++;  // one term per uncoupled direction, in direction order
      const std::int64_t a = x + kOffset[d][0], b = y + kOffset[d][1], c = z + kOffset[d][2];
      const bool inGrid = a >= 0 && b >= 0 && c >= 0 && a < in.nx && b < in.ny && c < in.nz;
      const std::int32_t j = inGrid ? in.unknownOfSample[std::size_t(a + std::int64_t(in.nx) * (b + std::int64_t(in.ny) * c))] : -1;
      if (j >= 0) {
        out.neighbours[std::size_t(i) * 6 + d] = j;
        out.diagonal[std::size_t(i)] += 1.0 - in.termWeight[std::size_t(term)];
        if (d & 1) ++thinWalls;
      } else {
        out.termRow.push_back(in.termRow[std::size_t(term)]);
        out.termWeight.push_back(in.termWeight[std::size_t(term)]);
      }
    }
    out.termStart[std::size_t(i) + 1] = std::int64_t(out.termRow.size());
  }
  return out;
}

struct SolveRun {
  int vertices = 0;
  double setupSeconds = 0.0, solveSeconds = 0.0;
  int iterations = 0;          // max over blocks (Jacobi: sweeps)
  double meanIterations = 0.0; // mean over blocks (Jacobi) or vertices (OpenVDB)
  bool converged = true;
  std::vector<double> kept;    // #U x kKeptVertices
};

// Copies lane l of a #U x lanes block into column k of kept (#U x keep).
void keepLane(const std::vector<double>& x, int lanes, int l, std::vector<double>& kept, std::size_t keep, std::size_t k) {
  const std::size_t n = x.size() / std::size_t(lanes);
  for (std::size_t i = 0; i < n; ++i) kept[i * keep + k] = x[i * std::size_t(lanes) + std::size_t(l)];
}

// Ours. all = false: only the kept vertices, as one block.
// tolerance: the residual target (the bake's by default; tighter for the "exact" solutions).
SolveRun solveOurs(const LaplaceSystem& sys, const BoundaryValues& values, int vertexCount, const std::vector<int>& keep,
                   bool all, double tolerance = kResidualTarget, int maxIterations = 200,
                   harmonic::Smoother smoother = harmonic::MgpcgOptions{}.smoother) {
  SolveRun run;
  auto t0 = std::chrono::steady_clock::now();
  harmonic::MgpcgOptions mg;
  mg.smoother = smoother;
  if (smoother == harmonic::Smoother::Jacobi) mg.boundarySweeps = 2;  // its best setting (docs/harmonic.md)
  mg.tolerance = tolerance;
  mg.maxIterations = maxIterations;
  const harmonic::Mgpcg solver(sys, mg);
  run.setupSeconds = secondsSince(t0);
  run.kept.assign(std::size_t(sys.unknownCount) * keep.size(), 0.0);
  if (!all) {
    const BoundaryValues sub = selectColumns(values, keep);
    const int lanes = int(keep.size());
    std::vector<double> b(std::size_t(sys.unknownCount) * std::size_t(lanes)), x(b.size());
    t0 = std::chrono::steady_clock::now();
    sys.assembleRhs(sub, 0, lanes, b.data());
    const harmonic::SolveReport rep = solver.solve(b.data(), x.data(), lanes);
    run.solveSeconds = secondsSince(t0);
    run.vertices = lanes;
    run.iterations = rep.iterations;
    run.meanIterations = rep.iterations;
    run.converged = rep.allConverged();
    run.kept = std::move(x);
    return run;
  }
  const int width = std::min(kBlockLanes, vertexCount);
  auto ws = solver.makeWorkspace(width);
  std::vector<double> b(std::size_t(sys.unknownCount) * std::size_t(width)), x(b.size()), part;
  int blocks = 0;
  for (int first = 0; first < vertexCount; first += width) {
    const int lanes = std::min(width, vertexCount - first);
    t0 = std::chrono::steady_clock::now();
    sys.assembleRhs(values, first, lanes, b.data());
    const harmonic::SolveReport rep =
        lanes == width ? solver.solve(b.data(), x.data(), *ws) : solver.solve(b.data(), x.data(), lanes);
    run.solveSeconds += secondsSince(t0);
    run.iterations = std::max(run.iterations, rep.iterations);
    run.meanIterations += rep.iterations;
    ++blocks;
    run.converged = run.converged && rep.allConverged();
    part.assign(x.begin(), x.begin() + std::ptrdiff_t(std::size_t(sys.unknownCount) * std::size_t(lanes)));
    for (std::size_t k = 0; k < keep.size(); ++k)
      if (keep[k] >= first && keep[k] < first + lanes) keepLane(part, lanes, keep[k] - first, run.kept, keep.size(), k);
  }
  run.vertices = vertexCount;
  run.meanIterations /= std::max(1, blocks);
  return run;
}

// Joshi's scheme on the same system: x <- x + D^-1 (b - A x) (each unknown the average of its
// neighbours, cut neighbours through their Gibou terms), from x = 0, until max |change| < 1e-5.
// The change of a sweep is D^-1 r, so relativeChange > 0 instead stops at
// ||D^-1 r||_inf < relativeChange * ||D^-1 b||_inf: our MGPCG's own stopping rule.
SolveRun solveJacobi(const Level& L, int vertexCount, const std::vector<int>& keep, double relativeChange = 0.0) {
  SolveRun run;
  const LaplaceSystem& sys = L.system;
  const std::int32_t n = sys.unknownCount;
  run.kept.assign(std::size_t(n) * keep.size(), 0.0);
  // Joshi's original solves one cage vertex at a time (our blocking is part of what is measured).
  const int width = 1;
  std::vector<double> b(std::size_t(n) * std::size_t(width)), x(b.size()), y(b.size()), part;
  int blocks = 0;
  for (int first = 0; first < vertexCount; first += width) {
    const int lanes = std::min(width, vertexCount - first);
    const auto t0 = std::chrono::steady_clock::now();
    sys.assembleRhs(L.values, first, lanes, b.data());
    std::fill(x.begin(), x.end(), 0.0);
    double target = kJacobiChange;
    if (relativeChange > 0.0) {
      double scaledB = 0.0;
      for (std::int32_t i = 0; i < n; ++i) scaledB = std::max(scaledB, std::abs(b[std::size_t(i)]) / sys.diagonal[std::size_t(i)]);
      target = relativeChange * scaledB;
    }
    int sweeps = 0;
    double change = HUGE_VAL;
    while (change >= target && sweeps < kJacobiCap) {
      sys.multiply(x.data(), y.data(), lanes);
      change = tbb::parallel_reduce(
          tbb::blocked_range<std::int32_t>(0, n, 2048), 0.0,
          [&](const tbb::blocked_range<std::int32_t>& r, double m) {
            for (std::int32_t i = r.begin(); i < r.end(); ++i) {
              const double inv = 1.0 / sys.diagonal[std::size_t(i)];
              for (int l = 0; l < lanes; ++l) {
                const std::size_t e = std::size_t(i) * std::size_t(lanes) + std::size_t(l);
                const double dx = inv * (b[e] - y[e]);
                x[e] += dx;
                m = std::max(m, std::abs(dx));
              }
            }
            return m;
          },
          [](double a, double c) { return std::max(a, c); });
      ++sweeps;
    }
    run.solveSeconds += secondsSince(t0);
    run.iterations = std::max(run.iterations, sweeps);
    run.meanIterations += sweeps;
    ++blocks;
    run.converged = run.converged && change < target;
    part.assign(x.begin(), x.begin() + std::ptrdiff_t(std::size_t(n) * std::size_t(lanes)));
    for (std::size_t k = 0; k < keep.size(); ++k)
      if (keep[k] >= first && keep[k] < first + lanes) keepLane(part, lanes, keep[k] - first, run.kept, keep.size(), k);
  }
  run.vertices = vertexCount;
  run.meanIterations /= std::max(1, blocks);
  return run;
}

// Coarse interior samples far from the cage, with the trilinear stencil of the fine grid.
struct Probes {
  std::vector<std::int32_t> coarse;                // coarse unknown
  std::vector<std::array<std::int32_t, 8>> fine;   // fine unknowns at the 8 corners
  std::vector<std::array<double, 8>> weight;
  std::int64_t far = 0, skipped = 0;               // far enough from the cage; of those, corners not all unknowns
};

Probes makeProbes(const Cage& cage, const Level& coarse, const Level& fine) {
  const LaplaceSystem& cs = coarse.system;
  const std::int32_t n = cs.unknownCount;
  const double minDistance = kInteriorDistance * cage.diagonal;
  std::vector<char> isFar(std::size_t(n), 0);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 256), [&](const tbb::blocked_range<std::int32_t>& r) {
    for (std::int32_t i = r.begin(); i < r.end(); ++i) {
      std::int32_t x, y, z;
      cs.coordinates(i, x, y, z);
      const Vec3 p = coarse.domain.toWorld(Vec3(x, y, z));
      double d2 = HUGE_VAL;
      for (const Triangle& t : cage.triangles) {
        Vec3 bary;
        const Vec3 q = closestPointOnTriangle(p, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary);
        d2 = std::min(d2, squaredNorm(q - p));
      }
      isFar[std::size_t(i)] = d2 >= minDistance * minDistance;
    }
  });
  Probes probes;
  const LaplaceSystem& fs = fine.system;
  for (std::int32_t i = 0; i < n; ++i) {
    if (!isFar[std::size_t(i)]) continue;
    ++probes.far;
    std::int32_t x, y, z;
    cs.coordinates(i, x, y, z);
    const Vec3 q = fine.domain.toIndex(coarse.domain.toWorld(Vec3(x, y, z)));
    const int i0 = int(std::floor(q.x)), j0 = int(std::floor(q.y)), k0 = int(std::floor(q.z));
    const double f[3] = {q.x - i0, q.y - j0, q.z - k0};
    std::array<std::int32_t, 8> corner{};
    std::array<double, 8> w{};
    bool ok = i0 >= 0 && j0 >= 0 && k0 >= 0 && i0 + 1 < fs.nx && j0 + 1 < fs.ny && k0 + 1 < fs.nz;
    for (int c = 0; c < 8 && ok; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const std::int64_t s = (i0 + dx) + std::int64_t(fs.nx) * ((j0 + dy) + std::int64_t(fs.ny) * (k0 + dz));
      corner[std::size_t(c)] = fs.unknownOfSample[std::size_t(s)];
      ok = corner[std::size_t(c)] >= 0;
      w[std::size_t(c)] = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
    }
    if (!ok) {
      ++probes.skipped;
      continue;
    }
    probes.coarse.push_back(i);
    probes.fine.push_back(corner);
    probes.weight.push_back(w);
  }
  return probes;
}

// max |w - w_256| over the probes and kept vertices.
double errorVsReference(const Probes& p, const std::vector<double>& kept, const std::vector<double>& reference, std::size_t keep) {
  double worst = 0.0;
  for (std::size_t s = 0; s < p.coarse.size(); ++s)
    for (std::size_t k = 0; k < keep; ++k) {
      double ref = 0.0;
      for (int c = 0; c < 8; ++c) ref += p.weight[s][std::size_t(c)] * reference[std::size_t(p.fine[s][std::size_t(c)]) * keep + k];
      worst = std::max(worst, std::abs(kept[std::size_t(p.coarse[s]) * keep + k] - ref));
    }
  return worst;
}

double maxDifference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

struct SolverRow {
  std::string workload;
  int resolution = 0;
  std::int64_t unknowns = 0;
  int vertices = 0;
  std::string iterations;
  double setup = 0.0, solve = 0.0;
  double oursSetup = 0.0, oursSolve = 0.0;  // ours on the same grid and vertices (speed-up base)
  bool isOurs = false, isReference = false;
  double error = -1.0;     // vs w_256 (probes); < 0: not measured
  double algebraic = -1.0;  // max |w - w_exact| of the system it solves, kept vertices, all unknowns
};

std::string fmtSeconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", s);
  return b;
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--quick] [--cages NAME,...] [--no-bakes] [--no-baselines] [--ours-only] [--vdb-tolerance T,...] [--vdb-api-tolerance T] [--jacobi-128] [--data DIR]\n"
               "  --quick          bakes at 64 and 128 only (baselines unchanged)\n"
               "  --cages          bake rows for these cages (default Ogre,ManHead,SpikyBox,WireSphere)\n"
               "  --ours-only      solver rows for our MGPCG only (no OpenVDB or Jacobi baselines)\n"
               "  --vdb-tolerance  OpenVDB PCG relative tolerances, ||r||_inf <= T ||b||_inf, one row each (default 1e-8,1e-10,1e-11)\n"
               "  --vdb-api-tolerance  tolerance of the row calling tools::poisson::solveWithBoundaryConditions per\n"
               "                   vertex (rebuilds matrix and factorisation each call; default 1e-10, 0: no row)\n"
               "  --jacobi-128     the two Jacobi rows at 128 as well (minutes)\n"
               "  --data           data folder holding qmvc/ (default %s)\n",
               argv0, CAGEBAKE_BENCH_DATA_DIR);
  return 64;
}

int run(int argc, char** argv) {
  std::string dataDir = CAGEBAKE_BENCH_DATA_DIR;
  std::vector<std::string> cages = {"Ogre", "ManHead", "SpikyBox", "WireSphere"};
  bool quick = false, bakes = true, baselines = true, runJacobi = true, jacobiAt128 = false;
  std::vector<double> vdbTolerances = {1e-8, 1e-10, 1e-11};
  double vdbApiTolerance = 1e-10;  // the tools::poisson one-call row (0: none)
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      usage(argv[0]);
      return 0;
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--no-bakes") {
      bakes = false;
    } else if (a == "--no-baselines") {
      baselines = false;
    } else if (a == "--jacobi-128") {
      jacobiAt128 = true;
    } else if (a == "--ours-only") {  // part (B) without the OpenVDB and Jacobi rows
      vdbTolerances.clear();
      vdbApiTolerance = 0.0;
      runJacobi = false;
    } else if (a == "--cages" && k + 1 < argc) {
      cages.clear();
      std::stringstream ss(argv[++k]);
      std::string name;
      while (std::getline(ss, name, ','))
        if (!name.empty()) cages.push_back(name);
      if (cages.empty()) return usage(argv[0]);
    } else if (a == "--vdb-tolerance" && k + 1 < argc) {
      vdbTolerances.clear();
      std::stringstream ss(argv[++k]);
      std::string item;
      while (std::getline(ss, item, ',')) {
        char* end = nullptr;
        const double t = std::strtod(item.c_str(), &end);
        if (item.empty() || *end != '\0' || !(t > 0.0 && t < 1.0)) return usage(argv[0]);
        vdbTolerances.push_back(t);
      }
      if (vdbTolerances.empty()) return usage(argv[0]);
    } else if (a == "--vdb-api-tolerance" && k + 1 < argc) {
      char* end = nullptr;
      vdbApiTolerance = std::strtod(argv[++k], &end);
      if (*end != '\0' || !(vdbApiTolerance >= 0.0 && vdbApiTolerance < 1.0)) return usage(argv[0]);
    } else if (a == "--data" && k + 1 < argc) {
      dataDir = argv[++k];
    } else {
      return usage(argv[0]);
    }
  }
  const std::vector<int> resolutions = quick ? std::vector<int>{64, 128} : std::vector<int>{64, 128, 256};
  const auto tStart = std::chrono::steady_clock::now();

  std::printf("cagebake harmonic bake benchmark\n");
  std::printf("hardware_concurrency: %u   build type: %s\n", std::thread::hardware_concurrency(), CAGEBAKE_BENCH_BUILD_TYPE);
  std::printf("cli: %s\ndata: %s/qmvc\n\n", CAGEBAKE_BIN, dataDir.c_str());
  std::fflush(stdout);

  // (A)
  std::vector<BakeRow> bakeRows;
  if (bakes) {
    char tmpl[] = "/tmp/cagebake_bench_XXXXXX";
    const char* dir = ::mkdtemp(tmpl);
    if (!dir) {
      std::fprintf(stderr, "cannot create a temporary folder\n");
      return 73;
    }
    for (const std::string& name : cages)
      for (int n : resolutions) {
        std::fprintf(stderr, "bake %s at %d...\n", name.c_str(), n);
        bakeRows.push_back(runBake(dataDir + "/qmvc/" + name + "_Cage.obj", name, n, dir));
      }
    ::rmdir(dir);
  }

  // (B)
  std::vector<SolverRow> solverRows;
  std::vector<std::string> notes;
  if (baselines) {
    const Cage cage = loadCage(dataDir + "/qmvc/Ogre_Cage.obj");
    const int V = int(cage.vertexCount());
    std::vector<int> keep;
    for (int k = 0; k < std::min(kKeptVertices, V); ++k) keep.push_back(int(std::int64_t(k) * V / std::min(kKeptVertices, V)));
    const std::size_t K = keep.size();

    std::fprintf(stderr, "reference: ours at 256, %zu vertices...\n", K);
    const Level fine = makeLevel(cage, 256);
    const SolveRun ref = solveOurs(fine.system, fine.values, V, keep, /*all=*/false);
    solverRows.push_back({"ours MGPCG (reference w_256)", 256, fine.system.unknownCount, ref.vertices,
                          std::to_string(ref.iterations), ref.setupSeconds, ref.solveSeconds, ref.setupSeconds,
                          ref.solveSeconds, true, true, -1.0, -1.0});
    if (!ref.converged) notes.push_back("WARNING: the 256 reference solve did not converge");

    for (int n : {64, 128}) {
      std::fprintf(stderr, "solvers at %d...\n", n);
      const Level L = makeLevel(cage, n);
      const Probes probes = makeProbes(cage, L, fine);
      const SolveRun ours = solveOurs(L.system, L.values, V, keep, /*all=*/true);
      // "Exact" solutions of the kept vertices (residual target 1e-12) of our system and of the
      // system OpenVDB solves (thin walls coupled): the algebraic error of each solver.
      const SolveRun exact = solveOurs(L.system, L.values, V, keep, /*all=*/false, kExactTolerance, 2000);
      std::int64_t thinWalls = 0;
      const LaplaceSystem coupled = coupledLikeOpenVdb(L.system, thinWalls);
      const SolveRun exactCoupled = solveOurs(coupled, L.values, V, keep, /*all=*/false, kExactTolerance, 2000);
      if (!exact.converged || !exactCoupled.converged)
        notes.push_back("WARNING: an exact (1e-12) solve at " + std::to_string(n) + " did not converge");
      {
        char b[512];
        std::snprintf(b, sizeof b,
                      "n = %d: %lld cut segments between two unknowns (walls/gaps thinner than a voxel); coupling them as "
                      "OpenVDB must changes the exact solution by up to %.2e (error vs w_256 %.2e instead of %.2e)",
                      n, (long long)thinWalls, maxDifference(exactCoupled.kept, exact.kept),
                      errorVsReference(probes, exactCoupled.kept, ref.kept, K), errorVsReference(probes, exact.kept, ref.kept, K));
        notes.push_back(b);
      }
      SolverRow o{"ours MGPCG, blocks of 16", n, L.system.unknownCount, ours.vertices, std::to_string(ours.iterations),
                  ours.setupSeconds, ours.solveSeconds, ours.setupSeconds, ours.solveSeconds, true, false,
                  errorVsReference(probes, ours.kept, ref.kept, K), maxDifference(ours.kept, exact.kept)};
      solverRows.push_back(o);
      if (!ours.converged) notes.push_back("WARNING: ours at " + std::to_string(n) + " did not converge");
      // Ablation: the same solver with the damped-Jacobi smoother (the default before red-black
      // Gauss-Seidel); its speed-up column is what the smoother change gained.
      std::fprintf(stderr, "  ours with the Jacobi smoother at %d...\n", n);
      const SolveRun oursJacobi =
          solveOurs(L.system, L.values, V, keep, /*all=*/true, kResidualTarget, 200, harmonic::Smoother::Jacobi);
      solverRows.push_back({"ours, damped-Jacobi smoother", n, L.system.unknownCount, oursJacobi.vertices,
                            std::to_string(oursJacobi.iterations), oursJacobi.setupSeconds, oursJacobi.solveSeconds,
                            ours.setupSeconds, ours.solveSeconds, false, false,
                            errorVsReference(probes, oursJacobi.kept, ref.kept, K), maxDifference(oursJacobi.kept, exact.kept)});
      if (!oursJacobi.converged) notes.push_back("WARNING: ours (Jacobi smoother) at " + std::to_string(n) + " did not converge");
      {
        char b[256];
        std::snprintf(b, sizeof b,
                      "n = %d: %lld interior samples >= %.0f%% diagonal from the cage, %lld of them skipped (a fine corner "
                      "not an unknown), %zu probes",
                      n, (long long)probes.far, 100 * kInteriorDistance, (long long)probes.skipped, probes.coarse.size());
        notes.push_back(b);
      }

      std::vector<int> all(static_cast<std::size_t>(V));
      for (int v = 0; v < V; ++v) all[std::size_t(v)] = v;
      std::string vdbNote;
      // One OpenVDB row: api = false builds the matrix and factorisation once, true calls the
      // one-call tools::poisson API per vertex (everything rebuilt each time).
      auto runVdb = [&](double vdbTolerance, bool api) {
        bench::VdbPoissonOptions vo;
        vo.relativeTolerance = vdbTolerance;
        vo.perVertexApi = api;
        std::vector<double> vdbKept;
        std::fprintf(stderr, "  OpenVDB %s at %d, tolerance %.0e...\n", api ? "poisson API" : "PCG", n, vdbTolerance);
        const bench::VdbPoissonResult vdb = bench::solveWithOpenVdbPoisson(L.system, L.values, all, keep, vo, vdbKept);
        int itMax = 0, failed = 0;
        double itMean = 0.0, relMax = 0.0;
        for (std::size_t v = 0; v < vdb.iterations.size(); ++v) {
          itMax = std::max(itMax, vdb.iterations[v]);
          itMean += vdb.iterations[v];
          relMax = std::max(relMax, vdb.relativeError[v]);
          failed += !vdb.success[v];
        }
        itMean /= std::max<std::size_t>(1, vdb.iterations.size());
        char its[64];
        std::snprintf(its, sizeof its, "%d (mean %.0f)", itMax, itMean);
        char workload[96];
        if (api) std::snprintf(workload, sizeof workload, "poisson::solveWithBC rel %.0e per vertex", vdbTolerance);
        else std::snprintf(workload, sizeof workload, "OpenVDB PCG-IC rel %.0e, 1 vertex/solve", vdbTolerance);
        solverRows.push_back({workload, n, vdb.unknowns, int(vdb.iterations.size()), its,
                              api ? 0.0 : vdb.setupSeconds, vdb.solveSeconds, ours.setupSeconds, ours.solveSeconds, false, false,
                              errorVsReference(probes, vdbKept, ref.kept, K), maxDifference(vdbKept, exactCoupled.kept)});
        char b[512];
        if (vdbNote.empty()) {
          std::snprintf(b, sizeof b,
                        "n = %d OpenVDB: preconditioner %s; cut segments between two unknowns (coupled by OpenVDB): %lld; "
                        "boundary functor source vs our rhs (vertex 0): max diff %.1e; functor calls without a term: %lld; "
                        "tolerance reached:",
                        n, vdb.incompleteCholesky ? "incomplete Cholesky" : "Jacobi (IC failed)",
                        (long long)vdb.thinWallSegments, vdb.sourceCheck, (long long)vdb.anomalies);
          vdbNote = b;
        }
        std::snprintf(b, sizeof b, " %.0e%s by %d/%zu vertices (worst ||r||/||b|| %.2e);", vdbTolerance,
                      api ? " (API)" : "", int(vdb.iterations.size()) - failed, vdb.iterations.size(), relMax);
        vdbNote += b;
      };
      for (const double vdbTolerance : vdbTolerances) runVdb(vdbTolerance, false);
      if (vdbApiTolerance > 0.0) runVdb(vdbApiTolerance, true);
      if (!vdbNote.empty()) notes.push_back(vdbNote);  // --ours-only: no OpenVDB rows

      if ((n == 64 || (n == 128 && jacobiAt128)) && runJacobi) {
        std::fprintf(stderr, "  Jacobi at %d...\n", n);
        const SolveRun jac = solveJacobi(L, V, keep);
        char sw[64];
        std::snprintf(sw, sizeof sw, "%d sweeps (mean %.0f)", jac.iterations, jac.meanIterations);
        solverRows.push_back({"Joshi Jacobi to change < 1e-5", n, L.system.unknownCount, jac.vertices, sw, 0.0,
                              jac.solveSeconds, ours.setupSeconds, ours.solveSeconds, false, false,
                              errorVsReference(probes, jac.kept, ref.kept, K), maxDifference(jac.kept, exact.kept)});
        if (!jac.converged) notes.push_back("WARNING: Jacobi hit its sweep cap");
        // The same iteration stopped by our rule, for the speed-up at an equal stopping test.
        std::fprintf(stderr, "  Jacobi at %d to our residual target...\n", n);
        const SolveRun jacSame = solveJacobi(L, V, keep, kResidualTarget);
        std::snprintf(sw, sizeof sw, "%d sweeps (mean %.0f)", jacSame.iterations, jacSame.meanIterations);
        char name[64];
        std::snprintf(name, sizeof name, "Jacobi to ours: |D^-1 r| < %.0e |D^-1 b|", kResidualTarget);
        solverRows.push_back({name, n, L.system.unknownCount, jacSame.vertices, sw, 0.0, jacSame.solveSeconds,
                              ours.setupSeconds, ours.solveSeconds, false, false,
                              errorVsReference(probes, jacSame.kept, ref.kept, K), maxDifference(jacSame.kept, exact.kept)});
        if (!jacSame.converged) notes.push_back("WARNING: Jacobi (our stopping rule) hit its sweep cap");
      }
    }
  }

  // The table.
  std::printf("Table (all figures measured in this run; seconds are wall-clock)\n\n");
  if (bakes) {
    std::printf("(A) bakes: `cagebake bake CAGE -o TMP.vdb --resolution N --json --quiet`, figures from its JSON\n");
    std::printf("%-10s %4s %10s %9s %5s %8s %8s %8s %8s %8s %8s %8s %9s %9s\n", "cage", "N", "unknowns", "band", "iter",
                "voxelize", "system", "solve", "band", "sdf", "write", "total", "peak RSS", "file");
    std::printf("%-10s %4s %10s %9s %5s %8s %8s %8s %8s %8s %8s %8s %9s %9s\n", "", "", "", "", "", "s", "s", "s", "s", "s",
                "s", "s", "MB", "MB");
    for (const BakeRow& r : bakeRows) {
      if (!r.ok && r.unknowns == 0) {
        std::printf("%-10s %4d   failed: %s\n", r.cage.c_str(), r.resolution, r.failure.c_str());
        continue;
      }
      std::printf("%-10s %4d %10lld %9lld %5d %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %9.1f %9.1f%s\n", r.cage.c_str(),
                  r.resolution, (long long)r.unknowns, (long long)r.band, r.iterations, r.seconds[0], r.seconds[1],
                  r.seconds[2], r.seconds[3], r.seconds[4], r.seconds[5], r.total, r.peakRss / 1e6, r.fileBytes / 1e6,
                  r.ok ? "" : ("  (" + r.failure + ")").c_str());
    }
    std::printf("\n");
  }
  if (baselines) {
    std::printf("(B) solvers, Ogre cage, same grid and boundary rows; speed-up = baseline / ours on the same grid and "
                "vertices;\n    error = max |w - w_256| over %d vertices at interior samples >= %.0f%% diagonal from the "
                "cage;\n    alg. error = max |w - w_exact| over all unknowns of the same vertices, w_exact = MGPCG to 1e-12 on the system that\n    solver solves (OpenVDB: ours with the thin walls coupled, see notes)\n",
                kKeptVertices, 100 * kInteriorDistance);
    std::printf("%-40s %4s %9s %5s %22s %8s %8s %9s %9s %10s %10s\n", "workload", "N", "unknowns", "verts", "iterations",
                "setup s", "solve s", "speed-up", "(+setup)", "error", "alg. error");
    for (const SolverRow& r : solverRows) {
      char up[32] = "-", upAll[32] = "-", err[32] = "ref", same[32] = "-";
      if (!r.isOurs) {
        std::snprintf(up, sizeof up, "%.1fx", r.solve / r.oursSolve);
        std::snprintf(upAll, sizeof upAll, "%.1fx", (r.setup + r.solve) / (r.oursSetup + r.oursSolve));
      }
      if (!r.isReference) std::snprintf(err, sizeof err, "%.2e", r.error);
      if (r.algebraic >= 0) std::snprintf(same, sizeof same, "%.2e", r.algebraic);
      std::printf("%-40s %4d %9lld %5d %22s %8s %8s %9s %9s %10s %10s\n", r.workload.c_str(), r.resolution,
                  (long long)r.unknowns, r.vertices, r.iterations.c_str(), fmtSeconds(r.setup).c_str(),
                  fmtSeconds(r.solve).c_str(), up, upAll, err, same);
    }
    std::printf("\nnotes:\n");
    std::printf("  ours: residual target ||D^-1 r||_inf <= %.0e ||D^-1 b||_inf (the bake's), tiny-theta %.0e, setup = "
                "multigrid hierarchy; the 256 reference solves only the %d kept vertices (one block)\n",
                kResidualTarget, kTinyTheta, kKeptVertices);
    std::printf("  OpenVDB: setup = index tree + createISLaplacianWithBoundaryConditions (staggered) + IC factorisation "
                "(serial), built once; its triangular solves are serial too; the poisson::solveWithBC row calls "
                "tools::poisson::solveWithBoundaryConditions (staggered) per vertex, which rebuilds all of that each call\n");
    std::printf("  Jacobi: x <- x + D^-1 (b - A x) on our system (the 6-neighbour average away from the cage), from 0, "
                "one cage vertex at a time (Joshi's original); its change per sweep is D^-1 r, so the second Jacobi row stops by our "
                "rule (the first by Joshi's, an absolute 1e-5)\n");
    for (const std::string& s : notes) std::printf("  %s\n", s.c_str());
  }
  std::printf("\nbenchmark wall time: %.1f s\n", secondsSince(tStart));
  bool failed = false;
  for (const BakeRow& r : bakeRows) failed = failed || !r.ok;
  for (const std::string& n : notes) failed = failed || n.rfind("WARNING", 0) == 0;
  return failed ? 1 : 0;  // the table is printed either way
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_bench_harmonic", run, argc, argv); }
