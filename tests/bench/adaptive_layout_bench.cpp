// Adaptive layout benchmark (docs/harmonic.md "Adaptive levels"): for each cage and resolution,
// the voxelisation, the layout, the composite system and the multigrid prolongations, with the
// unknowns per level against the uniform grid's and the seconds of each phase. Built by default,
// not registered with ctest. Run:
//   build/bin/cagebake_bench_adaptive [--levels L] [--band B] [--level-width W] [--level-growth G] [--grade C] [--edge-grade C]
//                                     [--no-mg] CAGE.obj N [N ...] [-- CAGE2.obj N ...]
// --grade C adds gradedSegmentDemand(c = C fine voxels, mu = 1/2) toward the cage's re-entrant
// edges (interior dihedral > 210 degrees); --edge-grade C the same toward every cage edge.
// Peak RSS is the process's so far (rows in order).
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "adaptive_layout.h"
#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/bake/reentrant_patch.h"
#include "cagebake/grids/mesh_io.h"
#include "composite_prolongation.h"
#include "composite_system.h"
#include "sparse_voxelizer.h"

using namespace cagebake;

namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Wall seconds since t (reset), and the process's CPU seconds since the last call in `cpu`.
double since(std::chrono::steady_clock::time_point& t, double* cpu = nullptr) {
  static double lastCpu = cpuSeconds();
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  const double c = cpuSeconds();
  if (cpu) *cpu = c - lastCpu;
  lastCpu = c;
  return s;
}

double peakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

double gEdgeGrade = 0.0;  // --edge-grade C

void row(const std::string& path, const Cage& cage, int n, const harmonic::AdaptiveLayoutOptions& base, double grade,
         bool mg) {
  auto t = std::chrono::steady_clock::now();
  double cVox = 0, cLayout = 0, cSystem = 0, cMg = 0;
  since(t);
  const BakeDomain d = makeBakeDomain(cage, n);
  // The sparse voxeliser (the adaptive bake's; the same classes and cuts as voxelizeCage).
  const SparseCageVoxelization vox = voxelizeCageSparse(cage, d);
  const double tVox = since(t, &cVox);
  harmonic::AdaptiveLayoutOptions o = base;
  if (grade > 0.0) {
    std::vector<std::array<std::array<double, 3>, 2>> segments;
    for (const Segment& s : reentrantEdges(cage, 210.0)) {
      const Vec3 a = d.toIndex(s.a), b = d.toIndex(s.b);
      segments.push_back({std::array<double, 3>{a.x, a.y, a.z}, std::array<double, 3>{b.x, b.y, b.z}});
    }
    o.demand = harmonic::gradedSegmentDemand(segments, grade, 0.5, o.maxLevels);
  }
  if (gEdgeGrade > 0.0) {  // every cage edge (AdaptiveBakeOptions::edgeGradeVoxels)
    std::vector<std::array<std::array<double, 3>, 2>> segments;
    for (const auto& e : cage.edges) {
      const Vec3 a = d.toIndex(cage.vertices[e[0]]), b = d.toIndex(cage.vertices[e[1]]);
      segments.push_back({std::array<double, 3>{a.x, a.y, a.z}, std::array<double, 3>{b.x, b.y, b.z}});
    }
    const auto more = harmonic::gradedSegmentDemand(segments, gEdgeGrade, 0.5, o.maxLevels);
    o.demand.insert(o.demand.end(), more.begin(), more.end());
  }
  const harmonic::AdaptiveLayout layout = harmonic::buildAdaptiveLayout(vox.input(), o);
  const double tLayout = since(t, &cLayout);
  const harmonic::CompositeSystem sys = harmonic::buildCompositeSystem(vox.input(), layout);
  const double tSystem = since(t, &cSystem);
  std::vector<std::int64_t> perLevel(std::size_t(layout.levels()), 0);
  for (std::int32_t v : sys.nodeOfUnknown) {
    const std::uint16_t mask = sys.nodes.cornerLevels[std::size_t(v)];
    int top = 0;
    for (int l = 0; l < layout.levels(); ++l)
      if (mask & (1u << l)) top = l;
    ++perLevel[std::size_t(top)];
  }
  std::vector<std::int32_t> mgUnknowns;
  double tMg = 0.0;
  if (mg) {
    const harmonic::CompositeProlongations p = harmonic::buildCompositeProlongations(sys, layout);
    tMg = since(t, &cMg);
    for (const auto& k : p.unknownKeys) mgUnknowns.push_back(std::int32_t(k.size()));
  }
  std::printf("%s N=%d dims %dx%dx%d uniform %lld unknowns %d (%.3fx) nnz %lld hanging %lld/%lld\n", path.c_str(), n,
              d.dims[0], d.dims[1], d.dims[2], (long long)vox.insideSamples, sys.unknownCount,
              double(sys.unknownCount) / double(vox.insideSamples), (long long)sys.matrix.value.size(),
              (long long)sys.edgeHangingNodes(), (long long)sys.faceHangingNodes());
  std::printf("  unknowns by coarsest level:");
  for (auto c : perLevel) std::printf(" %lld", (long long)c);
  std::printf("\n  leaves per level:");
  for (const auto& l : layout.leaves) std::printf(" %lld", (long long)l.size());
  if (mg) {
    std::printf("\n  MG unknowns:");
    for (auto c : mgUnknowns) std::printf(" %d", c);
  }
  std::printf("\n  wall s: voxelise %.2f layout %.2f system %.2f prolongations %.2f; CPU s: %.2f %.2f %.2f %.2f; peak RSS %.0f MB\n",
              tVox, tLayout, tSystem, tMg, cVox, cLayout, cSystem, cMg, peakRssMb());
  std::printf("  composite system: %.2f CPU us per unknown\n", 1e6 * cSystem / double(std::max(sys.unknownCount, 1)));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  harmonic::AdaptiveLayoutOptions o;
  double grade = 0.0;
  bool mg = true;
  std::string cagePath;
  Cage cage;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--levels") o.maxLevels = std::atoi(next().c_str());
    else if (a == "--band") o.bandWidth = std::atoi(next().c_str());
    else if (a == "--level-width") o.levelWidth = std::atoi(next().c_str());
    else if (a == "--level-growth") o.levelGrowth = std::atof(next().c_str());
    else if (a == "--grade") grade = std::atof(next().c_str());
    else if (a == "--edge-grade") gEdgeGrade = std::atof(next().c_str());
    else if (a == "--no-mg") mg = false;
    else if (a == "--") cagePath.clear();
    else if (cagePath.empty()) {
      cagePath = a;
      cage = loadCage(a);
    } else {
      row(cagePath, cage, std::atoi(a.c_str()), o, grade, mg);
    }
  }
  return 0;
}
